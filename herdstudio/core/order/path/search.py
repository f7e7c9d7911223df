"""The motion-path problem, its pinned-order checks, and the exhaustive search (report §2.2.2).

``Problem`` is one search: a normalized matrix, the cycle kind, the extremes, the pins.
``exhaustive`` enumerates every path, exactly; the default uses it where the count is
small (<= ``EXHAUSTIVE_LIMIT`` paths: up to 10 kept snapshots for either kind). The
report's random search and Xu et al.'s annealing are in ``path.sampling``:

- ``random_search``: the report's random search. Each sample picks a length L uniformly
  in [2 (3 for a full cycle), N], then L - 2 of the other nodes uniformly, in random
  order. The report fixes start and stop; for a full cycle that would make the two
  extremes neighbours, so the second extreme takes a random place in the cycle instead.
- ``annealing_xu``: Xu et al.'s Algorithm 1 as published (T0 = 50000, K = 500,
  factor 0.992, limit 0.01: 1921 temperatures x 500 = 960,500 random paths), each new
  path drawn as in ``random_search``, with the acceptance test the right way round
  (a worse path is accepted with probability exp(-dC / T)), keeping the best path seen.
  Its candidates do not depend on the current path, so they are costed in batches.

The default optimizer (iterated local search) is in ``path.local`` (``path.sparse``
above 60 snapshots). Paths are node
indices of the problem's matrix; a half path runs extremes[0] -> extremes[1].
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from herdstudio.core.order.path.cost import LAMBDA1, LAMBDA2, batch_costs, min_length, path_cost
from herdstudio.core.project.model import CycleKind, Progress

EXHAUSTIVE_LIMIT = 500_000
"""Largest number of distinct paths the default enumerates instead of searching."""


@dataclass(frozen=True, slots=True)
class Problem:
    """One motion-path search: a normalized matrix, the kind, fixed extremes, pins.

    Attributes
    ----------
    distances : (m, m) float ndarray
        Normalized shape distances.
    kind : {"full", "half"}
    extremes : (int, int)
    pinned : tuple of int
        Nodes that must all be on the path in this relative order (read either way along a
        half path; cyclically, either way round, on a full one).
    lambda1, lambda2 : float
        The weights of Eq. 5.
    """

    distances: np.ndarray
    kind: CycleKind
    extremes: tuple[int, int]
    pinned: tuple[int, ...] = ()
    lambda1: float = LAMBDA1
    lambda2: float = LAMBDA2

    @property
    def size(self) -> int:
        return len(self.distances)

    def cost(self, path: Sequence[int]) -> float:
        return path_cost(
            self.distances, path, self.kind, lambda1=self.lambda1, lambda2=self.lambda2
        ).cost

    def costs(self, paths: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        """Batched costs; a path that breaks the pinned order costs inf."""
        costs = batch_costs(
            self.distances, paths, lengths, self.kind, lambda1=self.lambda1, lambda2=self.lambda2
        )
        if self.pinned:
            costs[~pinned_ok_batch(paths, lengths, self.pinned, self.kind)] = np.inf
        return costs

    def allows(self, path: Sequence[int]) -> bool:
        """Whether a path has the right ends/members for its kind and keeps the pinned order."""
        path = list(path)
        if len(path) < min_length(self.kind) or len(set(path)) != len(path):
            return False
        e1, e2 = self.extremes
        if self.kind == "half" and (path[0], path[-1]) != (e1, e2):
            return False
        if self.kind == "full" and not (e1 in path and e2 in path):
            return False
        return pinned_ok(path, self.pinned, self.kind)


@dataclass(frozen=True, slots=True)
class SearchResult:
    """The best path found, its cost and how many paths were costed to find it.

    Attributes
    ----------
    path : tuple of int
    cost : float
    evaluations : int
    """

    path: tuple[int, ...]
    cost: float
    evaluations: int


def pinned_ok(path: Sequence[int], pinned: Sequence[int], kind: CycleKind) -> bool:
    """Whether every pinned node is on ``path``, in the pinned relative order.

    Parameters
    ----------
    path : sequence of int
        Node indices in playing order.
    pinned : sequence of int
        The pinned nodes in their order.
    kind : {"half", "full"}
        Half: read either way along the path; full: cyclically, either way round.

    Returns
    -------
    bool
        True without pins.
    """
    if not pinned:
        return True
    index = {node: i for i, node in enumerate(path)}
    if any(node not in index for node in pinned):
        return False
    positions = [index[node] for node in pinned]
    if len(positions) < 2:
        return True
    steps = np.diff(positions)
    if kind == "half":
        return bool((steps > 0).all() or (steps < 0).all())
    descents = int((steps < 0).sum() + (positions[0] < positions[-1]))
    return descents in (1, len(positions) - 1)


def pinned_ok_batch(
    paths: np.ndarray, lengths: np.ndarray, pinned: Sequence[int], kind: CycleKind
) -> np.ndarray:
    """``pinned_ok`` for every row of a padded path batch.

    Parameters
    ----------
    paths : (B, W) int ndarray
        One path per row.
    lengths : (B,) int ndarray
        Nodes of each row that count.
    pinned : sequence of int
        The pinned nodes in their order.
    kind : {"half", "full"}
        As ``pinned_ok``.

    Returns
    -------
    (B,) bool ndarray
        Whether each row keeps the pinned order.
    """
    if not pinned:
        return np.ones(len(paths), dtype=bool)
    valid = np.arange(paths.shape[1])[None, :] < np.asarray(lengths)[:, None]
    hits = (paths[:, :, None] == np.asarray(pinned)[None, None, :]) & valid[:, :, None]
    present = hits.any(axis=1).all(axis=1)
    positions = hits.argmax(axis=1)  # (B, P)
    if len(pinned) < 2:
        return present
    steps = np.diff(positions, axis=1)
    if kind == "half":
        ordered = (steps > 0).all(axis=1) | (steps < 0).all(axis=1)
    else:
        descents = (steps < 0).sum(axis=1) + (positions[:, 0] < positions[:, -1])
        ordered = (descents == 1) | (descents == len(pinned) - 1)
    return present & ordered


# --- exhaustive ------------------------------------------------------------------


def count_paths(size: int, kind: CycleKind) -> int:
    """How many distinct paths (full cycles up to rotation and reflection) ``size`` nodes have.

    Parameters
    ----------
    size : int
        Nodes, both extremes included.
    kind : {"half", "full"}
        The cycle kind.

    Returns
    -------
    int
        The count.
    """
    inner = size - 2
    if kind == "half":
        return sum(math.perm(inner, k) for k in range(inner + 1))
    return sum(math.comb(inner, k) * math.factorial(k + 1) // 2 for k in range(1, inner + 1))


def _permutations(k: int, kind: CycleKind) -> np.ndarray:
    """Orders of k items (half) or of k + 1 items with the last one the 2nd extreme (full).

    For a full cycle, e1 sits first and the other k + 1 nodes follow; a cycle and its
    reflection are the same, so only orders whose first index is below their last are kept.
    """
    items = k if kind == "half" else k + 1
    orders = list(itertools.permutations(range(items)))
    perms = np.array(orders, dtype=np.intp).reshape(len(orders), items)
    if kind == "full":
        perms = perms[perms[:, 0] < perms[:, -1]]
    return perms


def exhaustive(problem: Problem, *, progress: Progress | None = None) -> SearchResult:
    """The exact optimum by enumerating every path (ties: the first enumerated).

    Parameters
    ----------
    problem : Problem
        The normalized matrix, kind, extremes and pins.
    progress : callable ``(done, total) -> None``, optional
        After each path length; may raise ``Cancelled``.

    Returns
    -------
    SearchResult
        The optimum, its cost and the paths costed.

    Raises
    ------
    ValueError
        No path satisfies the pins.
    """
    e1, e2 = problem.extremes
    inner = np.array([v for v in range(problem.size) if v not in (e1, e2)], dtype=np.intp)
    best_cost, best_path, evaluations = np.inf, None, 0
    first_k = 0 if problem.kind == "half" else 1
    ks = range(first_k, len(inner) + 1)
    for step, k in enumerate(ks):
        perms = _permutations(k, problem.kind)
        chosen = list(itertools.combinations(range(len(inner)), k))
        subsets = inner[np.array(chosen, dtype=np.intp).reshape(len(chosen), k)]
        if problem.kind == "full":
            subsets = np.hstack([subsets, np.full((len(subsets), 1), e2)])
        chunk = max(1, 200_000 // max(1, len(perms)))
        for start in range(0, len(subsets), chunk):
            block = subsets[start : start + chunk][:, perms]
            middles = block.reshape(block.shape[0] * block.shape[1], perms.shape[1])
            head = np.full((len(middles), 1), e1)
            parts = [head, middles] + ([np.full((len(middles), 1), e2)] * (problem.kind == "half"))
            paths = np.hstack(parts)
            lengths = np.full(len(paths), paths.shape[1])
            costs = problem.costs(paths, lengths)
            evaluations += len(paths)
            index = int(np.argmin(costs))
            if costs[index] < best_cost:
                best_cost, best_path = float(costs[index]), tuple(int(v) for v in paths[index])
        if progress is not None:
            progress(step + 1, len(ks))
    if best_path is None or not np.isfinite(best_cost):
        raise ValueError("no path satisfies the constraints")
    return SearchResult(best_path, best_cost, evaluations)

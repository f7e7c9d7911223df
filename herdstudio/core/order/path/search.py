"""Motion-path optimizers over a normalized snapshot graph (report §2.2.2, Appendix A).

Three searches behind ``path.motion.order_cycle(method=...)``:

- ``exhaustive``: every path, exact; used by the default where the count is small
  (<= ``EXHAUSTIVE_LIMIT`` paths: up to 10 kept snapshots for either kind).
- ``random_search``: the report's random search. Each sample picks a length L uniformly
  in [2 (3 for a full cycle), N], then L - 2 of the other nodes uniformly, in random
  order. The report fixes start and stop; for a full cycle that would make the two
  extremes neighbours, so the second extreme takes a random place in the cycle instead.
- ``annealing_xu``: Xu et al.'s Algorithm 1 as published (T0 = 50000, K = 500,
  factor 0.992, limit 0.01: 1921 temperatures x 500 = 960,500 random paths), each new
  path drawn as in ``random_search``, with the acceptance test the right way round
  (a worse path is accepted with probability exp(-dC / T)), keeping the best path seen.
  Its candidates do not depend on the current path, so they are costed in batches.

The default optimizer (iterated local search) is in ``path.local``. Paths are node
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

BATCH = 8192
"""Random paths costed per numpy batch."""

XU_SCHEDULE = {"t0": 50_000.0, "k": 500, "factor": 0.992, "limit": 0.01}
"""Xu et al. 2008, Appendix A."""


@dataclass(frozen=True, slots=True)
class Problem:
    """One motion-path search: a normalized (m, m) matrix, the kind, fixed extremes, pins.

    ``pinned`` nodes must all be on the path in this relative order (read either way
    along a half path; cyclically, either way round, on a full one).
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
    """The best path found, its cost and how many paths were costed to find it."""

    path: tuple[int, ...]
    cost: float
    evaluations: int


def pinned_ok(path: Sequence[int], pinned: Sequence[int], kind: CycleKind) -> bool:
    """Whether every pinned node is on ``path``, in the pinned relative order."""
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
    """``pinned_ok`` for every row of a padded path batch."""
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
    """How many distinct paths (full cycles up to rotation and reflection) ``size`` nodes have."""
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
    """The exact optimum by enumerating every path (ties: the first enumerated)."""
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


# --- the report's random search and Xu et al.'s annealing ---------------------------


def sample_paths(
    problem: Problem, rng: np.random.Generator, count: int
) -> tuple[np.ndarray, np.ndarray]:
    """``count`` random paths as in Appendix A, padded to (count, m), and their lengths.

    Pinned nodes are always drawn, and placed in pinned order, so that most samples
    are valid (``Problem.costs`` rules out the rest).
    """
    e1, e2 = problem.extremes
    size = problem.size
    inner = np.array([v for v in range(size) if v not in (e1, e2)], dtype=np.intp)
    pins = [v for v in problem.pinned if v not in (e1, e2)]
    is_pin = np.isin(inner, pins)
    shortest = max(min_length(problem.kind), 2 + len(pins))
    lengths = rng.integers(shortest, size + 1, size=count)
    k = lengths - 2
    keys = rng.random((count, len(inner))) - 2.0 * is_pin[None, :]
    chosen = np.argsort(keys, axis=1)  # pins first, then a uniform random subset
    shuffle = rng.random((count, len(inner)))
    shuffle[np.arange(len(inner))[None, :] >= k[:, None]] = np.inf
    order = np.take_along_axis(chosen, np.argsort(shuffle, axis=1), axis=1)
    middle = inner[order]
    if pins:
        slots = np.isin(middle, pins) & (np.arange(len(inner))[None, :] < k[:, None])
        middle[slots] = np.tile(_pin_order(problem, pins), count)
    rows = np.arange(count)
    paths = np.empty((count, size), dtype=np.intp)
    paths[:, 0] = e1
    if problem.kind == "half":
        paths[:, 1:-1] = middle
        paths[:, -1] = e2
        paths[rows, k + 1] = e2
        return paths, lengths
    slot = 1 + np.floor(rng.random(count) * (k + 1)).astype(np.intp)  # e2's place
    cols = np.arange(1, size)[None, :]
    source = np.where(cols < slot[:, None], cols - 1, cols - 2)
    source = np.clip(source, 0, len(inner) - 1)
    paths[:, 1:] = np.take_along_axis(middle, source, axis=1)
    paths[rows, slot] = e2
    return paths, lengths


def _pin_order(problem: Problem, pins: Sequence[int]) -> list[int]:
    """The pinned inner nodes in the order they must appear after e1."""
    pinned = list(problem.pinned)
    e1, e2 = problem.extremes
    if problem.kind == "half":
        reverse = (e1 in pinned and pinned.index(e1) == len(pinned) - 1) or (
            e2 in pinned and pinned.index(e2) == 0
        )
        return list(pins)[::-1] if reverse else list(pins)
    if e1 in pinned:
        start = pinned.index(e1)
        pinned = pinned[start:] + pinned[:start]
    return [v for v in pinned if v in pins]


def _best_of_batch(
    paths: np.ndarray,
    lengths: np.ndarray,
    costs: np.ndarray,
    best_cost: float,
    best_path: tuple[int, ...] | None,
) -> tuple[float, tuple[int, ...] | None]:
    """The best (cost, path) so far after a batch of costed random paths (ties: the earlier)."""
    index = int(np.argmin(costs))
    if costs[index] < best_cost:
        return float(costs[index]), tuple(int(v) for v in paths[index, : lengths[index]])
    return best_cost, best_path


def random_search(
    problem: Problem,
    *,
    rng: np.random.Generator,
    evaluations: int,
    progress: Progress | None = None,
) -> SearchResult:
    """The best of ``evaluations`` random paths (the report's method)."""
    best_cost, best_path, done = np.inf, None, 0
    while done < evaluations:
        count = min(BATCH, evaluations - done)
        paths, lengths = sample_paths(problem, rng, count)
        costs = problem.costs(paths, lengths)
        best_cost, best_path = _best_of_batch(paths, lengths, costs, best_cost, best_path)
        done += count
        if progress is not None:
            progress(done, evaluations)
    if best_path is None:
        raise ValueError("no random path satisfied the constraints")
    return SearchResult(best_path, best_cost, done)


def xu_evaluations(*, t0: float, k: int, factor: float, limit: float) -> int:
    """Paths drawn by Algorithm 1: K per temperature while T > limit, plus the first."""
    levels = 0
    temperature = t0
    while temperature > limit:
        levels += 1
        temperature *= factor
    return levels * k + 1


def annealing_xu(
    problem: Problem,
    *,
    rng: np.random.Generator,
    t0: float = XU_SCHEDULE["t0"],
    k: int = int(XU_SCHEDULE["k"]),
    factor: float = XU_SCHEDULE["factor"],
    limit: float = XU_SCHEDULE["limit"],
    progress: Progress | None = None,
) -> SearchResult:
    """Xu et al.'s Algorithm 1 with the acceptance test corrected; returns the best seen."""
    total = xu_evaluations(t0=t0, k=k, factor=factor, limit=limit)
    paths, lengths = sample_paths(problem, rng, 1)
    current = float(problem.costs(paths, lengths)[0])
    best_cost, best_path = current, tuple(int(v) for v in paths[0, : lengths[0]])
    temperature, in_level, done = t0, 0, 1
    while done < total:
        count = min(BATCH, total - done)
        paths, lengths = sample_paths(problem, rng, count)
        costs = problem.costs(paths, lengths)
        draws = rng.random(count)
        for cost, draw in zip(costs.tolist(), draws.tolist(), strict=True):
            delta = cost - current
            if delta <= 0 or draw < math.exp(-delta / temperature):
                current = cost
            in_level += 1
            if in_level == k:
                in_level, temperature = 0, temperature * factor
        best_cost, best_path = _best_of_batch(paths, lengths, costs, best_cost, best_path)
        done += count
        if progress is not None:
            progress(done, total)
    return SearchResult(best_path, best_cost, done)

"""The default optimizer on large snapshot graphs: iterated local search on candidate lists.

Used by ``motion_path`` above ``FULL_LIMIT`` kept snapshots, where ``path_local``'s
full neighbourhood gets slow (O(N^3) numbers per step) and big. Three changes make it
scale, each a standard trick of TSP heuristics:

- moves come from each node's ``NEIGHBOURS`` nearest neighbours (``path_moves``), so
  a descent step costs O(L * k) numbers instead of O(N^3);
- the sums ``r[v]`` (distance from v to the path's nodes, for Cd) are carried from one
  descent step to the next and updated by the node that came or went, O(N) instead of
  O(N L);
- kicks (a few random moves anywhere, as ``path_local.kick``) keep membership in an
  array, so a kick is O(L) instead of O(N L).

As in ``path_local``, a kicked path replaces the current one when it is no worse, the
best path seen is returned, and the run is deterministic for a given ``rng`` seed.
"""

from __future__ import annotations

import numpy as np

from herdstudio.core.order.path_cost import min_length
from herdstudio.core.order.path_local import start_path
from herdstudio.core.order.path_moves import Graph, SparseNeighbourhood
from herdstudio.core.order.path_search import Problem, SearchResult
from herdstudio.core.project.model import Progress

FULL_LIMIT = 60
"""Up to this many nodes the default runs ``path_local`` (full neighbourhood) unchanged."""

NEIGHBOURS = 10
"""Candidate-list length (nearest neighbours per node)."""

PROGRESS_EVERY = 10
"""Descent steps between progress reports (each one a chance for Stop)."""


def rounds(size: int) -> tuple[int, int]:
    """(most kick rounds, rounds without a new best before stopping) for ``size`` nodes."""
    return 60 + size // 2, max(30, size // 6)


def sparse_descend(
    graph: Graph, path: list[int], progress: Progress | None = None
) -> tuple[list[int], float, int]:
    """Steepest descent over the candidate-list moves: (path, cost, steps taken)."""
    steps, sums = 0, None
    while True:
        hood = SparseNeighbourhood(graph, path, sums)
        found = hood.best_move()
        if found is None:
            return path, hood.cost, steps + 1
        path = found[0]
        sums = hood.sums_after(path)
        steps += 1
        if progress is not None and steps % PROGRESS_EVERY == 0:
            progress(0, 1)


def global_kick(
    graph: Graph, path: list[int], rng: np.random.Generator, strength: int
) -> list[int]:
    """``strength`` random valid moves anywhere (remove, insert, replace, reverse, relocate).

    As ``path_local.kick``, with membership kept in an array so a move is O(L), not O(N L).
    """
    problem = graph.problem
    unused = np.ones(problem.size, dtype=bool)
    unused[path] = False
    for _ in range(strength):
        for _attempt in range(20):
            candidate = _random_move(problem, path, unused, rng)
            if candidate is not None and problem.allows(candidate):
                unused[path] = True
                unused[candidate] = False
                path = candidate
                break
    return path


def _random_move(
    problem: Problem, path: list[int], unused: np.ndarray, rng: np.random.Generator
) -> list[int] | None:
    length = len(path)
    lo, hi = (0, length) if problem.kind == "full" else (1, length - 1)
    move = int(rng.integers(5))
    if move in (0, 2) and (hi - lo < 1 or (move == 0 and length <= min_length(problem.kind))):
        return None
    outside = np.flatnonzero(unused) if move in (1, 2) else None
    if outside is not None and len(outside) == 0:
        return None
    if move == 0:  # remove
        i = int(rng.integers(lo, hi))
        return path[:i] + path[i + 1 :]
    if move == 1:  # insert
        at = int(rng.integers(1, length + (problem.kind == "full")))
        return path[:at] + [int(rng.choice(outside))] + path[at:]
    if move == 2:  # replace
        i = int(rng.integers(lo, hi))
        return path[:i] + [int(rng.choice(outside))] + path[i + 1 :]
    if hi - lo < 2:
        return None
    s, t = sorted(int(x) for x in rng.choice(np.arange(lo, hi), size=2, replace=False))
    if move == 3:  # reverse
        return path[:s] + path[s : t + 1][::-1] + path[t + 1 :]
    rest = path[:s] + path[s + 1 :]  # relocate
    return rest[:t] + [path[s]] + rest[t:]


def sparse_local_search(
    problem: Problem,
    *,
    rng: np.random.Generator,
    kicks: int | None = None,
    strength: int = 4,
    neighbours: int = NEIGHBOURS,
    progress: Progress | None = None,
) -> SearchResult:
    """Descend from ``path_local.start_path``, then rounds of local kick and descent.

    With ``kicks`` given, exactly that many rounds; by default at most ``rounds(size)[0]``
    rounds, stopping after ``rounds(size)[1]`` in a row without a new best (the stop
    depends only on the costs seen, so the run is deterministic per seed).
    ``progress`` is called at least every ``PROGRESS_EVERY`` descent steps.
    """
    graph = Graph.of(problem, neighbours)
    stop_early = kicks is None
    most, wait = rounds(problem.size)
    kicks = most if kicks is None else kicks

    def tick(_done: int, _total: int) -> None:
        if progress is not None:
            progress(round_, kicks)

    round_ = 0
    current, current_cost, evaluations = sparse_descend(graph, start_path(problem), tick)
    best, best_cost, since_best = current, current_cost, 0
    for round_ in range(kicks):
        if stop_early and since_best >= wait:
            break
        since_best += 1
        kicked = global_kick(graph, current, rng, strength)
        path, cost, counted = sparse_descend(graph, kicked, tick)
        evaluations += counted
        if cost <= current_cost + 1e-12:
            current, current_cost = path, cost
        if cost < best_cost - 1e-12:
            best, best_cost, since_best = path, cost, 0
        if progress is not None:
            progress(round_ + 1, kicks)
    if progress is not None:
        progress(kicks, kicks)
    return SearchResult(tuple(best), problem.cost(best), evaluations)

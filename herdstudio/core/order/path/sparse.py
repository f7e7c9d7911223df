"""The default optimizer on large snapshot graphs: iterated local search on candidate lists.

Used by ``path.motion`` above ``FULL_LIMIT`` kept snapshots, where ``path.local``'s
full neighbourhood gets slow (O(N^3) numbers per step) and big (the issue measured
28.5 s and 310 MB at 120 snapshots). The standard tricks of TSP heuristics make it scale:

- moves come from each node's ``NEIGHBOURS`` nearest neighbours (``path.moves``), so
  a descent step costs O(L * k) numbers instead of O(N^3);
- don't-look bits: after a kick, only moves at the nodes it (and each later move)
  touched are costed, until none improves; then the whole neighbourhood once more;
- the sums ``r[v]`` (distance from v to the path's nodes, for Cd) are carried from one
  step to the next and updated by the nodes that came or went: O(N), not O(N L);
- kicks (random moves anywhere, as ``path.kicks.kick``) keep membership in an array;
- a few independent kick chains (``chains``): on big graphs the basin a chain ends in
  varies more than a longer chain improves.

As in ``path.local``, a kicked path replaces the current one when it is no worse, the
best path seen is returned, and the run is deterministic for a given ``rng`` seed.
"""

from __future__ import annotations

import numpy as np

from herdstudio.core.order.path.graph import Graph, carried_sums
from herdstudio.core.order.path.kicks import random_move, start_path
from herdstudio.core.order.path.moves import SparseNeighbourhood
from herdstudio.core.order.path.search import Problem, SearchResult
from herdstudio.core.project.model import Progress

FULL_LIMIT = 60
"""Up to this many nodes the default runs ``path.local`` (full neighbourhood) unchanged."""

NEIGHBOURS = 10
"""Candidate-list length (nearest neighbours per node)."""

REFRESH = 64
"""Kick rounds between recomputations of the carried distance sums."""

PROGRESS_EVERY = 10
"""Descent steps between progress reports (each one a chance for Stop)."""


def chains(size: int) -> int:
    """Independent kick chains of a default run: 4 up to 100 nodes, 2 from 200 on.

    Parameters
    ----------
    size : int
        Nodes of the problem.

    Returns
    -------
    int
        2 to 4.
    """
    return max(2, min(4, 400 // size))


def rounds(size: int) -> tuple[int, int]:
    """(most kick rounds, rounds without a new best before stopping) of a chain.

    Parameters
    ----------
    size : int
        Nodes of the problem.

    Returns
    -------
    (int, int)
        ``40 + size // 2`` and ``max(25, size // 8)``.
    """
    return 40 + size // 2, max(25, size // 8)


def sparse_descend(
    graph: Graph,
    path: list[int],
    progress: Progress | None = None,
    active: np.ndarray | None = None,
    sums: np.ndarray | None = None,
) -> tuple[list[int], float, int, np.ndarray]:
    """Steepest descent over the candidate-list moves: (path, cost, moves costed, its ``r``).

    Don't-look bits, as in TSP local search: while ``active`` (a node mask) is set, only
    moves anchored at active nodes are costed, and the nodes each move touches join
    it; once none of those improves, the whole neighbourhood is checked, and the
    descent ends only when that finds nothing either (a true local optimum). ``sums``
    is the path's ``r`` if known (see ``path.graph.carried_sums``).

    Parameters
    ----------
    graph : Graph
        The problem and its candidate lists.
    path : list of int
        Where the descent starts.
    progress : callable ``(done, total) -> None``, optional
        Called every ``PROGRESS_EVERY`` steps; may raise ``Cancelled``.
    active : (N,) bool ndarray, optional
        The don't-look bits (None: every node).
    sums : (N,) float ndarray, optional
        ``r`` of ``path``.

    Returns
    -------
    (list of int, float, int, (N,) float ndarray)
        The local optimum, its cost, the candidate moves looked at, its ``r``.
    """
    steps, costed = 0, 0
    size, full = graph.problem.size, graph.problem.kind == "full"
    sides = _sides(path, size, full)
    while True:
        hood = SparseNeighbourhood(graph, path, sums, active)
        found = hood.best_move()
        costed += hood.costed
        if found is None:
            if active is None:
                return path, hood.cost, costed, hood.r
            active = None
            continue
        new = found[0]
        sums = hood.sums_after(new)
        new_sides = _sides(new, size, full)
        touched = new_sides != sides
        active = touched if active is None else active | touched
        path, sides = new, new_sides
        steps += 1
        if progress is not None and steps % PROGRESS_EVERY == 0:
            progress(0, 1)


def changed_nodes(old: list[int], new: list[int], size: int, full: bool) -> np.ndarray:
    """Mask of the nodes of ``new`` whose neighbours on the path differ from ``old``.

    Parameters
    ----------
    old, new : list of int
        Two paths.
    size : int
        Nodes of the problem.
    full : bool
        Whether the paths are closed (full cycles).

    Returns
    -------
    (size,) bool ndarray
        True at the nodes of ``new`` with another pair of path neighbours.
    """
    return _sides(new, size, full) != _sides(old, size, full)


def _sides(path: list[int], size: int, full: bool) -> np.ndarray:
    """Per node, a code of its unordered pair of path neighbours (-1: an end; off path: 0)."""
    p = np.asarray(path, dtype=np.intp)
    first, last = (p[-1:], p[:1]) if full else ([-1], [-1])
    before, after = np.concatenate([first, p[:-1]]), np.concatenate([p[1:], last])
    codes = np.zeros(size, dtype=np.int64)
    codes[p] = (np.minimum(before, after) + 2) * (size + 3) + np.maximum(before, after) + 2
    return codes


def global_kick(
    graph: Graph, path: list[int], rng: np.random.Generator, strength: int
) -> list[int]:
    """``strength`` random valid moves anywhere (remove, insert, replace, reverse, relocate).

    As ``path.kicks.kick``, with membership kept in an array so a move is O(L), not O(N L).

    Parameters
    ----------
    graph : Graph
        The problem.
    path : list of int
        The path to kick.
    rng : numpy.random.Generator
        Draws the moves.
    strength : int
        Random moves made.

    Returns
    -------
    list of int
        The kicked path (valid for the problem).
    """
    problem = graph.problem
    unused = np.ones(problem.size, dtype=bool)
    unused[path] = False
    for _ in range(strength):
        for _attempt in range(20):
            candidate = random_move(problem, path, unused, rng)
            if candidate is not None and problem.allows(candidate):
                unused[path] = True
                unused[candidate] = False
                path = candidate
                break
    return path


def sparse_local_search(
    problem: Problem,
    *,
    rng: np.random.Generator,
    kicks: int | None = None,
    strength: int = 4,
    neighbours: int = NEIGHBOURS,
    progress: Progress | None = None,
) -> SearchResult:
    """Descend from ``path.kicks.start_path``, then chains of kick-and-descend rounds.

    With ``kicks`` given, one chain of exactly that many rounds. By default ``chains(size)``
    independent chains from the same first local optimum (on big graphs the basin a
    chain ends in varies more than long chains improve), each of at most
    ``rounds(size)[0]`` rounds, stopping after ``rounds(size)[1]`` in a row without a
    new best (the stop depends only on the costs seen, so the run is deterministic per
    seed). ``progress`` is called at least every ``PROGRESS_EVERY`` descent steps.

    Parameters
    ----------
    problem : Problem
        The normalized matrix, kind, extremes and pins.
    rng : numpy.random.Generator
        Draws the kicks.
    kicks : int, optional
        One chain of exactly this many rounds.
    strength : int
        Random moves per kick.
    neighbours : int
        Candidate-list length.
    progress : callable ``(done, total) -> None``, optional
        May raise ``Cancelled``.

    Returns
    -------
    SearchResult
        The best path seen, its cost and the candidate moves looked at.
    """
    graph = Graph.of(problem, neighbours)
    default = (chains(problem.size), rounds(problem.size))
    runs, (most, wait) = default if kicks is None else (1, (kicks, 0))
    done = [0]

    def tick(_done: int, _total: int) -> None:
        if progress is not None:
            progress(min(done[0], runs * most), runs * most)

    start, cost, evaluations, sums = sparse_descend(graph, start_path(problem), tick)
    best, best_cost = start, cost
    for chain in range(runs):
        done[0] = chain * most
        path, path_cost, counted = _chain(
            graph, (start, cost, sums), rng, most, wait, strength, tick, done
        )
        evaluations += counted
        if path_cost < best_cost - 1e-12:
            best, best_cost = path, path_cost
    if progress is not None:
        progress(runs * most, runs * most)
    return SearchResult(tuple(best), problem.cost(best), evaluations)


def _chain(
    graph: Graph,
    start: tuple[list[int], float, np.ndarray],
    rng: np.random.Generator,
    most: int,
    wait: int,
    strength: int,
    tick: Progress,
    done: list[int],
) -> tuple[list[int], float, int]:
    """Up to ``most`` rounds of kick and descent (stop after ``wait`` idle rounds if > 0).

    A kicked path replaces the current one when it is no worse; the best is returned.
    """
    problem = graph.problem
    current, current_cost, sums = start
    best, best_cost, since_best, evaluations = current, current_cost, 0, 0
    for round_ in range(most):
        if wait and since_best >= wait:
            break
        since_best += 1
        kicked = global_kick(graph, current, rng, strength)
        touched = changed_nodes(current, kicked, problem.size, problem.kind == "full")
        fresh = round_ % REFRESH == 0  # carried sums drift by rounding: recompute now and then
        carried = None if fresh else carried_sums(problem.distances, sums, current, kicked)
        path, cost, counted, path_sums = sparse_descend(graph, kicked, tick, touched, carried)
        evaluations += counted
        if cost <= current_cost + 1e-12:
            current, current_cost, sums = path, cost, path_sums
        if cost < best_cost - 1e-12:
            best, best_cost, since_best = path, cost, 0
        done[0] += 1
        tick(0, 1)
    return best, best_cost, evaluations

"""The default motion-path optimizer: iterated local search with exact move costs.

A path is improved by the best of all neighbourhood moves (steepest descent):
insert an unused node into a step, remove a node, replace a node by an unused one,
relocate a node to another step, swap two nodes, reverse a segment (2-opt). The cost
(Eq. 5) depends on a path only through five sums (``path.cost.aggregate_cost``), and
each move changes them by a few table look-ups, so every move of every kind is costed
at once with numpy, exactly. A local optimum is then kicked (a few random moves) and
descended again; the kicked path replaces the current one when it is no worse, and the
best path seen is kept. The run is deterministic for a given ``rng`` seed.

Extremes stay on the path (a half path keeps them at its ends); pinned nodes stay on
it in their relative order (a move that would break it is skipped).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from herdstudio.core.order.path.cost import (
    aggregate_cost,
    min_length,
    removal_deltas,
    swap_deltas,
)
from herdstudio.core.order.path.kicks import kick, start_path
from herdstudio.core.order.path.search import Problem, SearchResult, pinned_ok
from herdstudio.core.project.model import Progress

IMPROVEMENT = 1e-12
"""A move must lower the cost by more than this to count (guards against rounding loops)."""


@dataclass(frozen=True, slots=True)
class _Move:
    """One kind of move from a path: sum changes over its parameter grid, and a builder."""

    ds1: np.ndarray
    ds2: np.ndarray
    dlength: int
    """Change of the node count, which is also the change of the step count."""
    dpairs: np.ndarray | None
    invalid: np.ndarray | None
    build: Callable[[int], list[int]]


class _Neighbourhood:
    """All moves from one path, costed exactly and at once.

    Each move kind yields the changes it makes to the path's five sums (step sum,
    squared step sum, step count, pair sum, node count) as arrays over its parameters,
    an ``invalid`` mask, and a builder of the new path; ``best_move`` costs them all in
    one ``aggregate_cost`` call.
    """

    def __init__(self, problem: Problem, path: list[int]) -> None:
        self.problem = problem
        self.path = path
        self.full = problem.kind == "full"
        d = problem.distances
        self.d, self.d2 = d, d * d
        p = np.asarray(path, dtype=np.intp)
        length = len(p)
        self.p, self.length = p, length
        positions = np.arange(length)
        self.prev_of = p[(positions - 1) % length]
        self.next_of = p[(positions + 1) % length]
        self.edge_a = p if self.full else p[:-1]
        self.edge_b = self.next_of if self.full else p[1:]
        self.w = d[self.edge_a, self.edge_b]
        self.w2 = self.w * self.w
        self.steps = len(self.w)
        self.s1, self.s2 = float(self.w.sum()), float(self.w2.sum())
        self.r = d[:, p].sum(axis=1)  # r[v] = sum of distances from v to the path's nodes
        self.pairs = 0.5 * float(self.r[p].sum())
        on_path = np.zeros(problem.size, dtype=bool)
        on_path[p] = True
        self.outside = np.flatnonzero(~on_path)
        keep = set(problem.extremes) | set(problem.pinned)
        self.movable = positions if self.full else positions[1:-1]
        self.removable = np.array([i for i in self.movable if path[i] not in keep], dtype=np.intp)
        self.cost = float(
            aggregate_cost(
                self.s1,
                self.s2,
                self.steps,
                self.pairs,
                length,
                lambda1=problem.lambda1,
                lambda2=problem.lambda2,
            )
        )

    def _at(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``d[a, b]`` (broadcast)."""
        return self.d[a, b]

    def _moves(self) -> Iterator[_Move]:
        yield from (
            self._insert(),
            self._remove(),
            self._replace(),
            self._exchange(),
            self._reverse(),
            self._relocate(),
            self._swap(),
        )

    def _insert(self) -> _Move | None:
        o = self.outside
        if len(o) == 0:
            return None
        a, b, v = self.edge_a[None, :], self.edge_b[None, :], o[:, None]
        ds1 = self.d[a, v] + self.d[v, b] - self.w[None, :]
        ds2 = self.d2[a, v] + self.d2[v, b] - self.w2[None, :]
        steps = self.steps

        def build(flat: int) -> list[int]:
            node, edge = divmod(flat, steps)
            return self.path[: edge + 1] + [int(o[node])] + self.path[edge + 1 :]

        return _Move(ds1, ds2, 1, np.repeat(self.r[o], steps), None, build)

    def _removal_deltas(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        v, a, b = self.p[positions], self.prev_of[positions], self.next_of[positions]
        return removal_deltas(self.d, a, v, b)

    def _remove(self) -> _Move | None:
        pos = self.removable
        if len(pos) == 0 or self.length - 1 < min_length(self.problem.kind):
            return None
        ds1, ds2 = self._removal_deltas(pos)

        def build(flat: int) -> list[int]:
            i = int(pos[flat])
            return self.path[:i] + self.path[i + 1 :]

        return _Move(ds1, ds2, -1, -self.r[self.p[pos]], None, build)

    def _replace(self) -> _Move | None:
        pos, o = self.removable, self.outside
        if len(pos) == 0 or len(o) == 0:
            return None
        u, a, b = self.p[pos][:, None], self.prev_of[pos][:, None], self.next_of[pos][:, None]
        v = o[None, :]
        ds1 = self.d[a, v] + self.d[v, b] - self.d[a, u] - self.d[u, b]
        ds2 = self.d2[a, v] + self.d2[v, b] - self.d2[a, u] - self.d2[u, b]
        dpairs = self.r[o][None, :] - self.d[u, v] - self.r[self.p[pos]][:, None]
        width = len(o)

        def build(flat: int) -> list[int]:
            i, node = divmod(flat, width)
            path = list(self.path)
            path[int(pos[i])] = int(o[node])
            return path

        return _Move(ds1, ds2, 0, dpairs, None, build)

    def _exchange(self) -> _Move | None:
        """Remove one node and insert an unused one into another step (``replace`` elsewhere)."""
        pos, o = self.removable, self.outside
        if len(pos) == 0 or len(o) == 0 or self.steps < 3:
            return None
        rs1, rs2 = self._removal_deltas(pos)
        u = self.p[pos]
        a, b, v = self.edge_a[None, None, :], self.edge_b[None, None, :], o[None, :, None]
        ds1 = rs1[:, None, None] + self.d[a, v] + self.d[v, b] - self.w[None, None, :]
        ds2 = rs2[:, None, None] + self.d2[a, v] + self.d2[v, b] - self.w2[None, None, :]
        dpairs = self.r[o][None, :] - self.d[u[:, None], o[None, :]] - self.r[u][:, None]
        dpairs = np.repeat(dpairs[:, :, None], self.steps, axis=2)
        edges = np.arange(self.steps)[None, None, :]
        before = ((pos - 1) % self.length)[:, None, None]
        invalid = (edges == pos[:, None, None]) | (edges == before)
        invalid = np.broadcast_to(invalid, ds1.shape)
        width, steps = len(o), self.steps

        def build(flat: int) -> list[int]:
            row, rest = divmod(flat, width * steps)
            node, edge = divmod(rest, steps)
            i = int(pos[row])
            path = self.path[:i] + self.path[i + 1 :]
            at = edge + 1 if edge < i else edge
            return path[:at] + [int(o[node])] + path[at:]

        return _Move(ds1, ds2, 0, dpairs, invalid, build)

    def _reverse(self) -> _Move | None:
        """2-opt: reverse path[i..j]; its two boundary steps are exchanged."""
        idx = self.movable
        if len(idx) < 2:
            return None
        i, j = idx[:, None], idx[None, :]
        a, b, c, e = self.prev_of[i], self.p[i], self.p[j], self.next_of[j]
        ds1 = self.d[a, c] + self.d[b, e] - self.d[a, b] - self.d[c, e]
        ds2 = self.d2[a, c] + self.d2[b, e] - self.d2[a, b] - self.d2[c, e]
        invalid = j <= i
        if self.full:
            invalid = invalid | ((i == 0) & (j == self.length - 1))
        width = len(idx)

        def build(flat: int) -> list[int]:
            row, col = divmod(flat, width)
            s, t = int(idx[row]), int(idx[col])
            return self.path[:s] + self.path[s : t + 1][::-1] + self.path[t + 1 :]

        return _Move(ds1, ds2, 0, None, invalid, build)

    def _relocate(self) -> _Move | None:
        pos = self.movable
        if len(pos) == 0 or self.length < 3:
            return None
        rs1, rs2 = self._removal_deltas(pos)
        v = self.p[pos][:, None]
        a, b = self.edge_a[None, :], self.edge_b[None, :]
        ds1 = rs1[:, None] + self.d[a, v] + self.d[v, b] - self.w[None, :]
        ds2 = rs2[:, None] + self.d2[a, v] + self.d2[v, b] - self.w2[None, :]
        edges = np.arange(self.steps)[None, :]
        before = (pos[:, None] - 1) % self.length
        invalid = (edges == pos[:, None]) | (edges == before)
        steps = self.steps

        def build(flat: int) -> list[int]:
            row, edge = divmod(flat, steps)
            i = int(pos[row])
            rest = self.path[:i] + self.path[i + 1 :]
            at = edge + 1 if edge < i else edge
            return rest[:at] + [self.path[i]] + rest[at:]

        return _Move(ds1, ds2, 0, None, invalid, build)

    def _swap(self) -> _Move | None:
        """Exchange two nodes that are not neighbours (neighbours: a 2-opt of two)."""
        pos = self.movable
        if len(pos) < 2:
            return None
        i, j = pos[:, None], pos[None, :]
        around = (self.prev_of[i], self.next_of[i]), (self.prev_of[j], self.next_of[j])
        ds1, ds2 = swap_deltas(self._at, self.p[i], self.p[j], *around)
        invalid = j <= i + 1
        if self.full:
            invalid = invalid | ((i == 0) & (j == self.length - 1))
        width = len(pos)

        def build(flat: int) -> list[int]:
            row, col = divmod(flat, width)
            s, t = int(pos[row]), int(pos[col])
            path = list(self.path)
            path[s], path[t] = path[t], path[s]
            return path

        return _Move(ds1, ds2, 0, None, invalid, build)

    def costs(self) -> np.ndarray:
        """The cost after each move of every kind (inf where a move is not allowed)."""
        moves = [move for move in self._moves() if move is not None]
        sizes = [move.ds1.size for move in moves]
        self._moves_made, self._offsets = moves, np.cumsum([0, *sizes])
        dlength = np.repeat([move.dlength for move in moves], sizes)
        zeros = [np.zeros(size) for size in sizes]
        dpairs = [z if m.dpairs is None else m.dpairs for m, z in zip(moves, zeros, strict=True)]
        costs = aggregate_cost(
            self.s1 + np.concatenate([move.ds1.ravel() for move in moves]),
            self.s2 + np.concatenate([move.ds2.ravel() for move in moves]),
            self.steps + dlength,
            self.pairs + np.concatenate([np.ravel(part) for part in dpairs]),
            self.length + dlength,
            lambda1=self.problem.lambda1,
            lambda2=self.problem.lambda2,
        )
        blocked = [
            z if m.invalid is None else m.invalid.ravel() for m, z in zip(moves, zeros, strict=True)
        ]
        costs[np.concatenate(blocked) != 0] = np.inf
        return costs

    def build(self, index: int) -> list[int] | None:
        """The path after move ``index`` of ``costs()``; None if it breaks the pinned order."""
        kind = int(np.searchsorted(self._offsets, index, side="right") - 1)
        path = self._moves_made[kind].build(int(index - self._offsets[kind]))
        if self.problem.pinned and not pinned_ok(path, self.problem.pinned, self.problem.kind):
            return None
        return path

    def best_move(self) -> tuple[list[int], float, int] | None:
        """The best improving move that keeps the pinned order, and how many were costed."""
        costs = self.costs()
        first = int(np.argmin(costs))  # the first of the cheapest, as the stable sort below
        if not costs[first] < self.cost - IMPROVEMENT:
            return None
        path = self.build(first)
        if path is not None:
            return path, float(costs[first]), len(costs)
        candidates = np.flatnonzero(costs < self.cost - IMPROVEMENT)
        for index in candidates[np.argsort(costs[candidates], kind="stable")]:
            path = self.build(int(index))
            if path is not None:
                return path, float(costs[index]), len(costs)
        return None


def descend(problem: Problem, path: list[int]) -> tuple[list[int], float, int]:
    """Steepest descent to a local optimum: (path, cost, moves costed).

    Parameters
    ----------
    problem : Problem
        The normalized matrix, kind, extremes and pins.
    path : list of int
        Where the descent starts (valid for the problem).

    Returns
    -------
    (list of int, float, int)
        The local optimum, its cost, the moves costed.
    """
    evaluations = 0
    while True:
        hood = _Neighbourhood(problem, path)
        found = hood.best_move()
        if found is None:
            return path, hood.cost, evaluations + 1
        path, _, counted = found
        evaluations += counted


def patience(size: int) -> int:
    """Rounds without a new best after which the default local search stops.

    Parameters
    ----------
    size : int
        Nodes of the problem.

    Returns
    -------
    int
        ``max(18, size**2 // 64)``.
    """
    return max(18, size * size // 64)


def iterated_local_search(
    problem: Problem,
    *,
    rng: np.random.Generator,
    kicks: int | None = None,
    strength: int = 4,
    progress: Progress | None = None,
) -> SearchResult:
    """Descend from the shortest path, then rounds of kick-and-descend.

    With ``kicks`` given, exactly that many rounds are run. By default (``kicks=None``)
    at most ``20 + 2 * size`` rounds are run, and the run stops early once
    ``patience(size)`` = ``max(18, size**2 // 64)`` rounds in a row have not improved
    the best path (18 rounds up to 34 nodes, 156 at 100): on small graphs the best is found
    within a few kicks, on large ones improvements come far apart (up to ~125 kicks on
    the 100-node benchmark graphs), so the patience grows faster than the size. The
    stop depends only on the costs seen, so the run stays deterministic per seed. The
    kicked path is kept when it is no worse than the current one (so plateaus are
    crossed); the best path seen is returned.

    Parameters
    ----------
    problem : Problem
        The normalized matrix, kind, extremes and pins.
    rng : numpy.random.Generator
        Draws the kicks.
    kicks : int, optional
        Exactly this many rounds.
    strength : int
        Random moves per kick.
    progress : callable ``(done, total) -> None``, optional
        After every round; may raise ``Cancelled``.

    Returns
    -------
    SearchResult
        The best path seen, its cost and the moves costed.
    """
    stop_early = kicks is None
    kicks = 20 + 2 * problem.size if kicks is None else kicks
    wait = patience(problem.size)
    current, current_cost, evaluations = descend(problem, start_path(problem))
    best, best_cost = current, current_cost
    since_best = 0
    for round_ in range(kicks):
        if stop_early and since_best >= wait:
            if progress is not None:
                progress(kicks, kicks)
            break
        since_best += 1
        path, cost, counted = descend(problem, kick(problem, current, rng, strength))
        evaluations += counted
        if cost <= current_cost + IMPROVEMENT:
            current, current_cost = path, cost
        if cost < best_cost - IMPROVEMENT:
            best, best_cost, since_best = path, cost, 0
        if progress is not None:
            progress(round_ + 1, kicks)
    return SearchResult(tuple(best), problem.cost(best), evaluations)

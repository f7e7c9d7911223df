"""Candidate-list moves of a motion path, for large snapshot graphs (``path.sparse``).

The full neighbourhood of ``path.local`` costs every insertion, exchange and 2-opt move:
O(N^2) to O(N^3) numbers per descent step. Here, as in the standard TSP heuristics,
a move must create a step to one of a node's ``k`` nearest neighbours (its candidate
list), which leaves O(L * k) moves per step (L = path length): insert an unused node
next to one of its neighbours, remove a node, replace a node by an unused neighbour of
its neighbours, exchange (one of the best removals with one of the best insertions),
move a segment of 1-3 nodes next to a neighbour (Or-opt, either way round), reverse a
segment so that a neighbour becomes adjacent (2-opt), swap two nodes. Every move is
costed exactly (Eq. 5 from the path's five sums, ``path.cost.aggregate_cost``), all at
once with numpy; ``best_move`` returns the cheapest one that keeps the pinned order.
Disallowed cells of each grid are dropped before any distance is gathered (through the
raveled matrix, ``Graph.flat``), which keeps a descent step to some 150 numpy calls.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from herdstudio.core.order.path.cost import aggregate_cost, min_length, step_deltas, swap_deltas
from herdstudio.core.order.path.graph import Graph, carried_sums, nonzero
from herdstudio.core.order.path.search import pinned_ok

IMPROVEMENT = 1e-12
"""A move must lower the cost by more than this to count (as in ``path.local``)."""

EXCHANGE_TOP = 40
"""Removals and insertions (each the best by its own cost) combined into exchanges."""

PIN_TRIES = 256
"""Improving moves tried, best first, for one that keeps the pinned order."""

SEGMENTS = (1, 2, 3)
"""Lengths of the segments moved by Or-opt."""


@dataclass(frozen=True, slots=True)
class _Moves:
    """One kind of move: the sum changes of its allowed moves (flat), and their builder.

    Only allowed moves are kept (a grid's disallowed cells are dropped before any
    distance is gathered), in grid order, so the first of the cheapest is the same move.
    """

    ds1: np.ndarray
    ds2: np.ndarray
    dlength: int
    dpairs: np.ndarray | None
    build: Callable[[int], list[int]]


class SparseNeighbourhood:
    """The candidate-list moves from one path, costed exactly and at once.

    Parameters
    ----------
    graph : Graph
    path : list of int
        The current path.
    r : (N,) float ndarray, optional
        Each node's summed distance to the path, carried from the last step.
    active : (N,) bool ndarray, optional
        Only moves anchored at these nodes are costed; None: every node.
    """

    def __init__(
        self,
        graph: Graph,
        path: list[int],
        r: np.ndarray | None = None,
        active: np.ndarray | None = None,
    ) -> None:
        """Moves from ``path``; ``r`` carried from the last step; only moves anchored at
        ``active`` nodes (a bool mask over the nodes; None: every node) are costed."""
        problem = graph.problem
        self.graph, self.path = graph, path
        self.full = problem.kind == "full"
        self.d, self.flat, self.nn, self.n = problem.distances, graph.flat, graph.nn, problem.size
        p = np.asarray(path, dtype=np.intp)
        length = len(p)
        self.p, self.length = p, length
        positions = np.arange(length)
        self.pos_of = np.full(problem.size, -1, dtype=np.intp)
        self.pos_of[p] = positions
        self.prev_of = np.concatenate([p[-1:], p[:-1]])
        self.next_of = np.concatenate([p[1:], p[:1]])
        self.edge_a = p if self.full else p[:-1]
        self.edge_b = self.next_of if self.full else p[1:]
        self.w = self.at(self.edge_a, self.edge_b)
        self.steps = len(self.w)
        self.s1, self.s2 = float(self.w.sum()), float((self.w * self.w).sum())
        if r is None:
            members = np.zeros(problem.size)
            members[p] = 1.0
            r = self.d @ members
        self.r = r  # r[v] = sum of distances from v to the path's nodes
        self.pairs = 0.5 * float(self.r[p].sum())
        self.movable = positions if self.full else positions[1:-1]
        near = np.ones(length, dtype=bool) if active is None else active[p]
        self.anchors = self.movable[near[self.movable]]
        self.removable = self.anchors[~graph.keep[p[self.anchors]]]
        edges = np.arange(self.steps)
        self.edges = edges if active is None else edges[near[edges] | near[(edges + 1) % length]]
        self.cost = self._aggregate(0.0, 0.0, 0, 0.0)
        self.costed = 0  # candidate moves looked at by the last ``costs()``, allowed or not
        self._near: np.ndarray | None = None

    def at(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``d[a, b]`` (broadcast) through the flat matrix."""
        return self.flat[a * self.n + b]

    def _aggregate(
        self,
        ds1: np.ndarray | float,
        ds2: np.ndarray | float,
        dlength: np.ndarray | int,
        dpairs: np.ndarray | float,
    ) -> np.ndarray | float:
        """Eq. 5 after moves that change the sums by these amounts."""
        problem = self.graph.problem
        return aggregate_cost(
            self.s1 + ds1,
            self.s2 + ds2,
            self.steps + dlength,
            self.pairs + dpairs,
            self.length + dlength,
            lambda1=problem.lambda1,
            lambda2=problem.lambda2,
        )

    def _batch(self, moves: list[_Moves]) -> np.ndarray:
        """Eq. 5 after every move of several kinds, in one pass (the same numbers as one
        kind at a time: sums that do not change stay scalars)."""
        if not moves:
            return np.zeros(0)
        ds1 = np.concatenate([m.ds1 for m in moves])
        ds2 = np.concatenate([m.ds2 for m in moves])
        if all(m.dlength == 0 and m.dpairs is None for m in moves):
            return self._aggregate(ds1, ds2, 0, 0.0)
        sizes = [len(m.ds1) for m in moves]
        dlength = np.repeat(np.array([m.dlength for m in moves], dtype=np.intp), sizes)
        dpairs = [np.zeros(len(m.ds1)) if m.dpairs is None else m.dpairs for m in moves]
        return self._aggregate(ds1, ds2, dlength, np.concatenate(dpairs))

    def sums_after(self, path: list[int]) -> np.ndarray:
        """``r`` of another path, updated from this one's by the nodes that came and went."""
        return carried_sums(self.d, self.r, self.path, path)

    # --- moves that change the node set -------------------------------------------

    def _insert(self) -> _Moves | None:
        edges = self.edges
        a, b = self.edge_a[edges], self.edge_b[edges]
        cand = np.concatenate([self.nn[a], self.nn[b]], axis=1)
        allowed = nonzero(self.pos_of[cand] < 0)
        if len(allowed) == 0:
            return None
        self.costed += cand.size
        row = allowed // cand.shape[1]
        v, edge = cand.ravel()[allowed], edges[row]
        self._inserted = v, edge
        ds1, ds2 = step_deltas([self.at(a[row], v), self.at(v, b[row])], [self.w[edge]])

        def build(flat: int) -> list[int]:
            at = int(edge[flat]) + 1
            return self.path[:at] + [int(v[flat])] + self.path[at:]

        return _Moves(ds1, ds2, 1, self.r[v], build)

    def _remove(self) -> _Moves | None:
        pos = self.removable
        if len(pos) == 0 or self.length - 1 < min_length(self.graph.problem.kind):
            return None
        self.costed += len(pos)
        v, a, b = self.p[pos], self.prev_of[pos], self.next_of[pos]
        ds1, ds2 = step_deltas([self.at(a, b)], [self.at(a, v), self.at(v, b)])

        def build(flat: int) -> list[int]:
            i = int(pos[flat])
            return self.path[:i] + self.path[i + 1 :]

        return _Moves(ds1, ds2, -1, -self.r[v], build)

    def _replace(self) -> _Moves | None:
        pos = self.removable
        if len(pos) == 0:
            return None
        before, after = self.prev_of[pos], self.next_of[pos]
        cand = np.concatenate([self.nn[before], self.nn[after]], axis=1)
        self.costed += cand.size
        allowed = nonzero(self.pos_of[cand] < 0)
        row = allowed // cand.shape[1]
        c, u, a, b = cand.ravel()[allowed], self.p[pos][row], before[row], after[row]
        new, old = [self.at(a, c), self.at(c, b)], [self.at(a, u), self.at(u, b)]
        ds1, ds2 = step_deltas(new, old)
        dpairs = self.r[c] - self.at(u, c) - self.r[u]

        def build(flat: int) -> list[int]:
            path = list(self.path)
            path[int(pos[row[flat]])] = int(c[flat])
            return path

        return _Moves(ds1, ds2, 0, dpairs, build)

    def _exchange(
        self, insert: _Moves | None, remove: _Moves | None, costs: np.ndarray
    ) -> _Moves | None:
        """One of the best removals with one of the best insertions elsewhere (``costs``:
        those of the insertions, then of the removals)."""
        if insert is None or remove is None or self.steps < 3:
            return None
        count = len(insert.ds1)
        top_i = _best(costs[:count], EXCHANGE_TOP)
        top_r = _best(costs[count : count + len(remove.ds1)], EXCHANGE_TOP)
        if len(top_i) == 0 or len(top_r) == 0:
            return None
        v, edge = self._inserted[0][top_i], self._inserted[1][top_i]
        pos = self.removable[top_r]
        u = self.p[pos]
        near = (edge[None, :] == pos[:, None]) | (edge[None, :] == (pos[:, None] - 1) % self.length)
        self.costed += near.size
        row, col = np.divmod(nonzero(~near), len(top_i))
        ds1 = remove.ds1[top_r][row] + insert.ds1[top_i][col]
        ds2 = remove.ds2[top_r][row] + insert.ds2[top_i][col]
        dpairs = self.r[v][col] - self.at(u[row], v[col]) - self.r[u][row]

        def build(flat: int) -> list[int]:
            i, at_edge = int(pos[row[flat]]), int(edge[col[flat]])
            path = self.path[:i] + self.path[i + 1 :]
            at = at_edge + 1 if at_edge < i else at_edge
            return path[:at] + [int(v[col[flat]])] + path[at:]

        return _Moves(ds1, ds2, 0, dpairs, build)

    # --- moves that keep the node set --------------------------------------------

    def _segments(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Or-opt's segments (start positions and lengths 1-3) with an active end, by
        length, then by start."""
        mov, shortest = self.movable, 3 if self.full else 2
        sizes = np.array([size for size in SEGMENTS if self.length - size >= shortest])
        if len(sizes) == 0 or len(mov) == 0:
            return None
        marked = np.zeros(self.length + SEGMENTS[-1], dtype=bool)
        marked[self.anchors] = True
        ends = mov[None, :] + sizes[:, None] - 1
        chosen = (ends <= mov[-1]) & (marked[mov][None, :] | marked[ends])
        rows, cols = chosen.nonzero()
        if len(rows) == 0:
            return None
        return mov[cols], sizes[rows]

    def _or_opt_allowed(
        self, cpos: np.ndarray, starts: np.ndarray, sizes: np.ndarray
    ) -> np.ndarray:
        """(segments, 2k, 2): whether the segment may go into the step after (0) or before
        (1) its candidate at path position ``cpos`` (-1: off the path): a step of the path
        that neither touches the segment nor lies inside it."""
        lo, hi = (starts - 1)[:, None], (starts + sizes - 1)[:, None]  # the steps it touches
        if self.full:
            on, length = cpos >= 0, self.length
            after = on & ((cpos - lo) % length > hi - lo)
            before = on & ((cpos - 1 - lo) % length > hi - lo)
        else:
            after = (cpos >= 0) & (cpos <= self.steps - 1) & ((cpos < lo) | (cpos > hi))
            before = (cpos >= 1) & ((cpos <= lo) | (cpos > hi + 1))
        return np.stack([after, before], axis=-1)

    def _or_opt(self) -> _Moves | None:
        """Move a segment of 1-3 nodes so that its first or last node is next to one of its
        neighbours (every segment length in one grid: segment x candidate x side)."""
        segments = self._segments()
        if segments is None:
            return None
        starts, sizes = segments
        length, k = self.length, self.nn.shape[1]
        first, last = self.p[starts], self.p[starts + sizes - 1]
        cpos = self.pos_of[np.concatenate([self.nn[first], self.nn[last]], axis=1)]
        self.costed += 2 * cpos.size
        allowed = nonzero(self._or_opt_allowed(cpos, starts, sizes))
        row, cell = np.divmod(allowed, 4 * k)
        edge = cpos.ravel()[allowed // 2] - allowed % 2  # (c, next c) or (prev c, c)
        if self.full:
            edge %= length
        flip = _flips(k).ravel()[cell]
        a, b = self.prev_of[starts], self.p[(starts + sizes) % length]
        rd1, rd2 = step_deltas([self.at(a, b)], [self.at(a, first), self.at(last, b)])
        f, t = first[row], last[row]
        left, right = np.where(flip, t, f), np.where(flip, f, t)  # next to x, next to y
        new = [self.at(self.edge_a[edge], left), self.at(right, self.edge_b[edge])]
        ds1, ds2 = step_deltas(new, [self.w[edge]])
        ds1, ds2 = ds1 + rd1[row], ds2 + rd2[row]

        def build(flat: int) -> list[int]:
            i, size, at_edge = int(starts[row[flat]]), int(sizes[row[flat]]), int(edge[flat])
            segment = self.path[i : i + size]
            rest = self.path[:i] + self.path[i + size :]
            at = (at_edge if at_edge < i else at_edge - size) + 1
            return rest[:at] + (segment[::-1] if flip[flat] else segment) + rest[at:]

        return _Moves(ds1, ds2, 0, None, build)

    def _near_anchors(self) -> np.ndarray:
        """(anchors, 2k) positions of the neighbours of each anchor's previous node, then of
        its next node's (-1: off the path); shared by 2-opt and swap."""
        if self._near is None:
            mov = self.anchors
            near = np.concatenate([self.nn[self.prev_of[mov]], self.nn[self.next_of[mov]]], axis=1)
            self._near = self.pos_of[near]
        return self._near

    def _two_opt(self) -> _Moves | None:
        """Reverse path[i..j] so that a node's neighbour becomes its new neighbour."""
        mov = self.anchors
        if len(self.movable) < 2 or len(mov) == 0:
            return None
        lo, hi = int(self.movable[0]), int(self.movable[-1])
        # from i: c in nn[prev(i)] gives j; from j: b in nn[next(j)] gives i
        k = self.nn.shape[1]
        rows, near = np.repeat(mov, k), self._near_anchors()
        i = np.concatenate([rows, near[:, k:].ravel()])
        j = np.concatenate([near[:, :k].ravel(), rows])
        valid = (i >= lo) & (j <= hi) & (i < j) & (i >= 0)
        if self.full:
            valid &= ~((i == 0) & (j == self.length - 1))
        self.costed += len(i)
        i, j = i[valid], j[valid]
        a, b, c, e = self.prev_of[i], self.p[i], self.p[j], self.next_of[j]
        ds1, ds2 = step_deltas([self.at(a, c), self.at(b, e)], [self.at(a, b), self.at(c, e)])

        def build(flat: int) -> list[int]:
            s, t = int(i[flat]), int(j[flat])
            return self.path[:s] + self.path[s : t + 1][::-1] + self.path[t + 1 :]

        return _Moves(ds1, ds2, 0, None, build)

    def _swap(self) -> _Moves | None:
        """Exchange two nodes that are not neighbours, one next to the other's neighbour."""
        mov = self.anchors
        if len(self.movable) < 2 or len(mov) == 0:
            return None
        lo, hi = int(self.movable[0]), int(self.movable[-1])
        i = np.repeat(mov, 2 * self.nn.shape[1])
        j = self._near_anchors().ravel()
        gap = (j - i) % self.length if self.full else np.abs(j - i)
        valid = (j >= lo) & (j <= hi) & (gap >= 2)
        if self.full:
            valid &= gap <= self.length - 2
        self.costed += len(i)
        i, j = i[valid], j[valid]
        ua, ub, va, vb = self.prev_of[i], self.next_of[i], self.prev_of[j], self.next_of[j]
        ds1, ds2 = swap_deltas(self.at, self.p[i], self.p[j], (ua, ub), (va, vb))

        def build(flat: int) -> list[int]:
            s, t = int(i[flat]), int(j[flat])
            path = list(self.path)
            path[s], path[t] = path[t], path[s]
            return path

        return _Moves(ds1, ds2, 0, None, build)

    # --- choosing ------------------------------------------------------------------

    def costs(self) -> np.ndarray:
        """The cost after each allowed candidate move, flat over every kind."""
        self.costed = 0
        insert, remove = self._insert(), self._remove()
        head = [m for m in (insert, remove, self._replace()) if m is not None]
        head_costs = self._batch(head)
        exchange = [m for m in (self._exchange(insert, remove, head_costs),) if m is not None]
        tail = [m for m in (self._or_opt(), self._two_opt(), self._swap()) if m is not None]
        self._made = head + exchange + tail
        self._offsets = np.cumsum([0, *(len(m.ds1) for m in self._made)])
        return np.concatenate([head_costs, self._batch(exchange), self._batch(tail)])

    def build(self, index: int) -> list[int]:
        """The path after move ``index`` of the last ``costs()`` (pinned order not checked)."""
        kind = int(np.searchsorted(self._offsets, index, side="right") - 1)
        return self._made[kind].build(int(index - self._offsets[kind]))

    def best_move(self) -> tuple[list[int], float] | None:
        """The best improving move that keeps the pinned order, or None at a local optimum."""
        flat = self.costs()
        if len(flat) == 0:  # nothing anchored at the active nodes can move
            return None
        limit = self.cost - IMPROVEMENT
        pinned, kind = self.graph.problem.pinned, self.graph.problem.kind
        first = int(np.argmin(flat))
        if not flat[first] < limit:
            return None
        if not pinned:
            return self.build(first), float(flat[first])
        candidates = nonzero(flat < limit)
        for index in candidates[np.argsort(flat[candidates], kind="stable")][:PIN_TRIES]:
            path = self.build(int(index))
            if pinned_ok(path, pinned, kind):
                return path, float(flat[index])
        return None


@functools.cache
def _flips(k: int) -> np.ndarray:
    """Or-opt's way round per candidate column: True where the segment goes in reversed."""
    flip = np.zeros((1, 2 * k, 2), dtype=bool)
    flip[0, :k, 1] = flip[0, k:, 0] = True
    flip.flags.writeable = False
    return flip


def _best(costs: np.ndarray, count: int) -> np.ndarray:
    """Indices of the ``count`` lowest finite costs, lowest first."""
    finite = np.isfinite(costs)
    index = None if finite.all() else nonzero(finite)  # None: every index, no copy
    values = costs if index is None else costs[index]
    top = np.argpartition(values, count - 1)[:count] if len(values) > count else None
    order = np.argsort(values if top is None else values[top], kind="stable")
    top = order if top is None else top[order]
    return top if index is None else index[top]

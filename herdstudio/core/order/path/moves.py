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
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from herdstudio.core.order.path.cost import aggregate_cost, min_length, removal_deltas
from herdstudio.core.order.path.search import Problem, pinned_ok

IMPROVEMENT = 1e-12
"""A move must lower the cost by more than this to count (as in ``path.local``)."""

EXCHANGE_TOP = 40
"""Removals and insertions (each the best by its own cost) combined into exchanges."""

PIN_TRIES = 256
"""Improving moves tried, best first, for one that keeps the pinned order."""

SEGMENTS = (1, 2, 3)
"""Lengths of the segments moved by Or-opt."""


def neighbour_lists(distances: np.ndarray, k: int) -> np.ndarray:
    """The (N, k) nearest other nodes of every node, nearest first (k capped at N - 1)."""
    n = len(distances)
    k = max(1, min(k, n - 1))
    masked = distances.copy()
    np.fill_diagonal(masked, np.inf)
    nearest = np.argpartition(masked, k - 1, axis=1)[:, :k]
    order = np.argsort(np.take_along_axis(masked, nearest, axis=1), axis=1, kind="stable")
    return np.take_along_axis(nearest, order, axis=1)


def carried_sums(d: np.ndarray, r: np.ndarray, old: list[int], new: list[int]) -> np.ndarray:
    """``r`` (each node's summed distance to the path) of ``new``, from that of ``old``."""
    on, was = np.zeros(len(r), dtype=bool), np.zeros(len(r), dtype=bool)
    on[new], was[old] = True, True
    added, gone = np.flatnonzero(on & ~was), np.flatnonzero(was & ~on)
    if len(added) == 0 and len(gone) == 0:
        return r
    return r + d[:, added].sum(axis=1) - d[:, gone].sum(axis=1)


@dataclass(frozen=True, slots=True)
class Graph:
    """A problem with what every neighbourhood reuses: squared distances, candidate lists."""

    problem: Problem
    d2: np.ndarray
    nn: np.ndarray
    keep: np.ndarray
    """Nodes that must stay on the path (extremes, pins)."""

    @classmethod
    def of(cls, problem: Problem, k: int) -> Graph:
        keep = np.zeros(problem.size, dtype=bool)
        keep[list(problem.extremes) + list(problem.pinned)] = True
        d = problem.distances
        return cls(problem, d * d, neighbour_lists(d, k), keep)


@dataclass(frozen=True, slots=True)
class _Moves:
    """One kind of move over a grid: sum changes, validity, and a builder of the new path."""

    ds1: np.ndarray
    ds2: np.ndarray
    dlength: int
    dpairs: np.ndarray | float
    valid: np.ndarray
    build: Callable[[int], list[int]]


class SparseNeighbourhood:
    """The candidate-list moves from one path, costed exactly and at once."""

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
        self.d, self.d2, self.nn = problem.distances, graph.d2, graph.nn
        p = np.asarray(path, dtype=np.intp)
        length = len(p)
        self.p, self.length = p, length
        positions = np.arange(length)
        self.pos_of = np.full(problem.size, -1, dtype=np.intp)
        self.pos_of[p] = positions
        self.prev_of = p[(positions - 1) % length]
        self.next_of = p[(positions + 1) % length]
        self.edge_a = p if self.full else p[:-1]
        self.edge_b = self.next_of if self.full else p[1:]
        self.w = self.d[self.edge_a, self.edge_b]
        self.w2 = self.w * self.w
        self.steps = len(self.w)
        self.s1, self.s2 = float(self.w.sum()), float(self.w2.sum())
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
        self.edges = edges[near[edges] | near[(edges + 1) % length]]
        self._insert_cand = np.zeros((0, 2 * self.nn.shape[1]), dtype=np.intp)
        self.cost = self._aggregate(0.0, 0.0, 0, 0.0)
        self.costed = 0  # moves costed by the last ``costs()``

    def _aggregate(
        self,
        ds1: np.ndarray | float,
        ds2: np.ndarray | float,
        dlength: int,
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

    def sums_after(self, path: list[int]) -> np.ndarray:
        """``r`` of another path, updated from this one's by the nodes that came and went."""
        return carried_sums(self.d, self.r, self.path, path)

    # --- moves that change the node set -------------------------------------------

    def _insert(self) -> _Moves | None:
        edges = self.edges
        a, b = self.edge_a[edges], self.edge_b[edges]
        cand = np.concatenate([self.nn[a], self.nn[b]], axis=1)
        self._insert_cand = cand
        valid = self.pos_of[cand] < 0
        if not valid.any():
            return None
        to, back, w = self.d[a[:, None], cand], self.d[cand, b[:, None]], self.w[edges][:, None]
        ds1 = to + back - w
        ds2 = to * to + back * back - w * w
        width = cand.shape[1]

        def build(flat: int) -> list[int]:
            row, col = divmod(flat, width)
            edge = int(edges[row])
            return self.path[: edge + 1] + [int(cand[row, col])] + self.path[edge + 1 :]

        return _Moves(ds1, ds2, 1, self.r[cand], valid, build)

    def _removal(self, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        v, a, b = self.p[pos], self.prev_of[pos], self.next_of[pos]
        return removal_deltas(self.d, self.d2, a, v, b)

    def _remove(self) -> _Moves | None:
        pos = self.removable
        if len(pos) == 0 or self.length - 1 < min_length(self.graph.problem.kind):
            return None
        ds1, ds2 = self._removal(pos)

        def build(flat: int) -> list[int]:
            i = int(pos[flat])
            return self.path[:i] + self.path[i + 1 :]

        valid = np.ones(len(pos), dtype=bool)
        return _Moves(ds1, ds2, -1, -self.r[self.p[pos]], valid, build)

    def _replace(self) -> _Moves | None:
        pos = self.removable
        if len(pos) == 0:
            return None
        u, a, b = self.p[pos][:, None], self.prev_of[pos][:, None], self.next_of[pos][:, None]
        cand = np.concatenate([self.nn[self.prev_of[pos]], self.nn[self.next_of[pos]]], axis=1)
        valid = self.pos_of[cand] < 0
        ac, cb, au, ub = self.d[a, cand], self.d[cand, b], self.d[a, u], self.d[u, b]
        ds1 = ac + cb - au - ub
        ds2 = ac * ac + cb * cb - au * au - ub * ub
        dpairs = self.r[cand] - self.d[u, cand] - self.r[u]
        width = cand.shape[1]

        def build(flat: int) -> list[int]:
            row, col = divmod(flat, width)
            path = list(self.path)
            path[int(pos[row])] = int(cand[row, col])
            return path

        return _Moves(ds1, ds2, 0, dpairs, valid, build)

    def _exchange(self, insert: _Moves | None, remove: _Moves | None) -> _Moves | None:
        """One of the best removals with one of the best insertions elsewhere."""
        if insert is None or remove is None or self.steps < 3:
            return None
        ins_cost = np.where(
            insert.valid, self._aggregate(insert.ds1, insert.ds2, 1, insert.dpairs), np.inf
        )
        top_i = _best(ins_cost.ravel(), EXCHANGE_TOP)
        top_r = _best(self._aggregate(remove.ds1, remove.ds2, -1, remove.dpairs), EXCHANGE_TOP)
        if len(top_i) == 0 or len(top_r) == 0:
            return None
        width = insert.valid.shape[1]
        row, col = np.divmod(top_i, width)
        v, edge = self._insert_cand[row, col], self.edges[row]
        pos = self.removable[top_r]
        u = self.p[pos]
        ds1 = remove.ds1[top_r][:, None] + insert.ds1.ravel()[top_i][None, :]
        ds2 = remove.ds2[top_r][:, None] + insert.ds2.ravel()[top_i][None, :]
        dpairs = self.r[v][None, :] - self.d[u[:, None], v[None, :]] - self.r[u][:, None]
        near = (edge[None, :] == pos[:, None]) | (edge[None, :] == (pos[:, None] - 1) % self.length)
        count = len(top_i)

        def build(flat: int) -> list[int]:
            row, col_ = divmod(flat, count)
            i, at_edge = int(pos[row]), int(edge[col_])
            path = self.path[:i] + self.path[i + 1 :]
            at = at_edge + 1 if at_edge < i else at_edge
            return path[:at] + [int(v[col_])] + path[at:]

        return _Moves(ds1, ds2, 0, dpairs, ~near, build)

    # --- moves that keep the node set --------------------------------------------

    def _or_opt(self) -> _Moves | None:
        """Move a segment of 1-3 nodes so that its first or last node is next to one of its
        neighbours (every segment length in one grid)."""
        length, full = self.length, self.full
        mov = self.movable
        marked = np.zeros(length, dtype=bool)
        marked[self.anchors] = True
        chosen, lengths = [], []
        for size in SEGMENTS:
            if length - size < (3 if full else 2):
                continue
            fits = mov[mov + size - 1 <= mov[-1]]
            chosen.append(fits[marked[fits] | marked[fits + size - 1]])
            lengths.append(np.full(len(chosen[-1]), size, dtype=np.intp))
        if not chosen or sum(len(c) for c in chosen) == 0:
            return None
        starts, sizes = np.concatenate(chosen), np.concatenate(lengths)
        first, last = self.p[starts], self.p[starts + sizes - 1]
        a, b = self.prev_of[starts], self.p[(starts + sizes) % length]
        ab, af, lb = self.d[a, b], self.d[a, first], self.d[last, b]
        rd1 = ab - af - lb
        rd2 = ab * ab - af * af - lb * lb
        k = self.nn.shape[1]
        cand = np.concatenate([self.nn[first], self.nn[last]], axis=1)
        cpos = self.pos_of[cand]
        q = np.empty((*cpos.shape, 2), dtype=cpos.dtype)  # edges (c, next c), (prev c, c)
        q[..., 0], q[..., 1] = cpos, cpos - 1
        if full:
            q = q % length
        on = (cpos >= 0)[:, :, None]
        rel = (q - (starts[:, None, None] - 1)) % length if full else q - starts[:, None, None] + 1
        touches = (rel >= 0) & (rel <= sizes[:, None, None])
        valid = on & ~touches & (q >= 0) & (q <= self.steps - 1)
        qs = np.minimum(np.maximum(q, 0), self.steps - 1)
        x, y = self.edge_a[qs], self.edge_b[qs]
        # the way round that puts the neighbour c next to the node it is a neighbour of
        flip = _flips(k)
        f, t = first[:, None, None], last[:, None, None]
        left, right = np.where(flip, t, f), np.where(flip, f, t)  # next to x, next to y
        xl, ry, wq = self.d[x, left], self.d[right, y], self.w[qs]
        ds1 = xl + ry - wq + rd1[:, None, None]
        ds2 = xl * xl + ry * ry - wq * wq + rd2[:, None, None]
        shape = ds1.shape

        def build(flat: int) -> list[int]:
            row, col, which = np.unravel_index(flat, shape)
            i, size, edge = int(starts[row]), int(sizes[row]), int(qs[row, col, which])
            segment = self.path[i : i + size]
            rest = self.path[:i] + self.path[i + size :]
            at = (edge if edge < i else edge - size) + 1
            return rest[:at] + (segment[::-1] if flip[0, col, which] else segment) + rest[at:]

        return _Moves(ds1, ds2, 0, 0.0, valid, build)

    def _two_opt(self) -> _Moves | None:
        """Reverse path[i..j] so that a node's neighbour becomes its new neighbour."""
        mov = self.anchors
        if len(self.movable) < 2 or len(mov) == 0:
            return None
        lo, hi = int(self.movable[0]), int(self.movable[-1])
        # from i: c in nn[prev(i)] gives j; from j: b in nn[next(j)] gives i
        i1 = np.repeat(mov, self.nn.shape[1])
        j1 = self.pos_of[self.nn[self.prev_of[mov]]].ravel()
        j2 = np.repeat(mov, self.nn.shape[1])
        i2 = self.pos_of[self.nn[self.next_of[mov]]].ravel()
        i, j = np.concatenate([i1, i2]), np.concatenate([j1, j2])
        valid = (i >= lo) & (j <= hi) & (i < j) & (i >= 0)
        if self.full:
            valid &= ~((i == 0) & (j == self.length - 1))
        i, j = np.where(valid, i, lo), np.where(valid, j, hi)
        a, b, c, e = self.prev_of[i], self.p[i], self.p[j], self.next_of[j]
        ac, be, ab, ce = self.d[a, c], self.d[b, e], self.d[a, b], self.d[c, e]
        ds1 = ac + be - ab - ce
        ds2 = ac * ac + be * be - ab * ab - ce * ce

        def build(flat: int) -> list[int]:
            s, t = int(i[flat]), int(j[flat])
            return self.path[:s] + self.path[s : t + 1][::-1] + self.path[t + 1 :]

        return _Moves(ds1, ds2, 0, 0.0, valid, build)

    def _swap(self) -> _Moves | None:
        """Exchange two nodes that are not neighbours, one next to the other's neighbour."""
        mov = self.anchors
        if len(self.movable) < 2 or len(mov) == 0:
            return None
        lo, hi = int(self.movable[0]), int(self.movable[-1])
        i = np.repeat(mov, 2 * self.nn.shape[1])
        near = np.concatenate([self.nn[self.prev_of[mov]], self.nn[self.next_of[mov]]], axis=1)
        j = self.pos_of[near].ravel()
        gap = (j - i) % self.length if self.full else np.abs(j - i)
        valid = (j >= lo) & (j <= hi) & (gap >= 2)
        if self.full:
            valid &= gap <= self.length - 2
        j = np.where(valid, j, i)
        u, v = self.p[i], self.p[j]
        ua, ub, va, vb = self.prev_of[i], self.next_of[i], self.prev_of[j], self.next_of[j]
        d = self.d
        new = d[ua, v], d[v, ub], d[va, u], d[u, vb]
        old = d[ua, u], d[u, ub], d[va, v], d[v, vb]
        ds1 = new[0] + new[1] + new[2] + new[3] - old[0] - old[1] - old[2] - old[3]
        ds2 = (
            new[0] * new[0] + new[1] * new[1] + new[2] * new[2] + new[3] * new[3]
            - old[0] * old[0] - old[1] * old[1] - old[2] * old[2] - old[3] * old[3]
        )  # fmt: skip

        def build(flat: int) -> list[int]:
            s, t = int(i[flat]), int(j[flat])
            path = list(self.path)
            path[s], path[t] = path[t], path[s]
            return path

        return _Moves(ds1, ds2, 0, 0.0, valid, build)

    # --- choosing ------------------------------------------------------------------

    def _all(self) -> list[_Moves]:
        insert, remove = self._insert(), self._remove()
        moves = [insert, remove, self._replace(), self._exchange(insert, remove)]
        moves.append(self._or_opt())
        moves += [self._two_opt(), self._swap()]
        return [m for m in moves if m is not None]

    def costs(self) -> np.ndarray:
        """The cost after each candidate move, flat over every kind (inf: not allowed)."""
        self._made = self._all()
        costs = [
            np.where(m.valid, self._aggregate(m.ds1, m.ds2, m.dlength, m.dpairs), np.inf).ravel()
            for m in self._made
        ]
        self._offsets = np.cumsum([0, *(len(c) for c in costs)])
        self.costed = int(self._offsets[-1])
        return np.concatenate(costs) if costs else np.zeros(0)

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
        candidates = np.flatnonzero(flat < limit)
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
    finite = np.flatnonzero(np.isfinite(costs))
    if len(finite) > count:
        finite = finite[np.argpartition(costs[finite], count - 1)[:count]]
    return finite[np.argsort(costs[finite], kind="stable")]

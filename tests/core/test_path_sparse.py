"""The candidate-list search for big flocks: exact move costs, constraints, progress, scale."""

from __future__ import annotations

import numpy as np
import pytest

from herdstudio.core.errors import Cancelled
from herdstudio.core.order.path import sparse as path_sparse
from herdstudio.core.order.path.graph import Graph, neighbour_lists
from herdstudio.core.order.path.local import iterated_local_search
from herdstudio.core.order.path.motion import order_cycle
from herdstudio.core.order.path.moves import SparseNeighbourhood
from herdstudio.core.order.path.search import Problem, pinned_ok
from herdstudio.core.order.path.sparse import global_kick, sparse_local_search

NO_OUTLIERS = 1e9


def curve_graph(n: int, seed: int) -> np.ndarray:
    """Distances of points along a noisy closed curve in 3-D (a gait-like snapshot graph)."""
    rng = np.random.default_rng(seed)
    t = rng.random(n) * 2 * np.pi
    points = np.column_stack([np.cos(t), np.sin(t), 0.3 * np.sin(2 * t)])
    points += 0.08 * rng.normal(size=(n, 3))
    d = np.linalg.norm(points[:, None] - points[None], axis=2)
    return d / d.max()


def problem(n: int, kind: str, seed: int, pinned: tuple[int, ...] = ()) -> Problem:
    d = curve_graph(n, seed)
    i, j = np.unravel_index(int(np.argmax(d)), d.shape)
    return Problem(d, kind, (int(min(i, j)), int(max(i, j))), pinned)  # type: ignore[arg-type]


def random_path(p: Problem, rng: np.random.Generator, length: int) -> list[int]:
    e1, e2 = p.extremes
    others = [v for v in rng.permutation(p.size).tolist() if v not in (e1, e2)]
    inner = others[: length - 2]
    if p.kind == "half":
        return [e1, *inner, e2]
    path = [e1, *inner]
    path.insert(int(rng.integers(1, len(path) + 1)), e2)
    return path


def test_neighbour_lists_are_the_nearest_others():
    d = curve_graph(50, 1)
    nn = neighbour_lists(d, 7)
    assert nn.shape == (50, 7)
    for v in range(50):
        assert v not in nn[v]
        expected = np.argsort(np.where(np.arange(50) == v, np.inf, d[v]), kind="stable")[:7]
        assert sorted(d[v, nn[v]]) == pytest.approx(sorted(d[v, expected]))
        assert list(d[v, nn[v]]) == sorted(d[v, nn[v]])


@pytest.mark.parametrize("kind", ["half", "full"])
@pytest.mark.parametrize("length", [3, 4, 12, 40])
def test_every_candidate_move_is_costed_exactly(kind, length):
    """The predicted cost of each move equals Eq. 5 of the path it builds, which is valid."""
    rng = np.random.default_rng(length)
    p = problem(70, kind, length)
    graph = Graph.of(p, 6)
    path = random_path(p, rng, length)
    hood = SparseNeighbourhood(graph, path)
    assert hood.cost == pytest.approx(p.cost(path), abs=1e-12)
    costs = hood.costs()
    finite = np.flatnonzero(np.isfinite(costs))
    assert len(finite) > 0
    for index in rng.choice(finite, size=min(400, len(finite)), replace=False):
        built = hood.build(int(index))
        assert p.allows(built), (index, built)
        assert costs[index] == pytest.approx(p.cost(built), abs=1e-10)


def test_carried_sums_match_recomputed_ones():
    rng = np.random.default_rng(3)
    p = problem(60, "half", 3)
    graph = Graph.of(p, 8)
    path = random_path(p, rng, 10)
    for _ in range(15):
        hood = SparseNeighbourhood(graph, path)
        costs = hood.costs()
        new = hood.build(int(rng.choice(np.flatnonzero(np.isfinite(costs)))))
        carried = hood.sums_after(new)
        assert carried == pytest.approx(SparseNeighbourhood(graph, new).r, abs=1e-9)
        path = new


@pytest.mark.parametrize("kind", ["half", "full"])
def test_search_keeps_extremes_and_pins_and_is_deterministic(kind):
    p = problem(90, kind, 5, pinned=(7, 30, 61))
    first = sparse_local_search(p, rng=np.random.default_rng(4), kicks=15)
    again = sparse_local_search(p, rng=np.random.default_rng(4), kicks=15)
    assert first == again
    assert p.allows(first.path)
    assert pinned_ok(first.path, p.pinned, kind)
    assert first.cost == pytest.approx(p.cost(first.path))
    if kind == "half":
        assert (first.path[0], first.path[-1]) == p.extremes


def test_kicks_stay_valid():
    rng = np.random.default_rng(0)
    p = problem(40, "full", 2, pinned=(3, 9))
    graph = Graph.of(p, 5)
    path = path_sparse.start_path(p)
    for _ in range(50):
        path = global_kick(graph, path, rng, 4)
        assert p.allows(path)


@pytest.mark.parametrize("n", [30, 60])
def test_up_to_sixty_the_default_is_the_full_neighbourhood_search(n):
    """Costs at N <= 60 are exactly those of the optimizer before the candidate lists."""
    assert path_sparse.FULL_LIMIT >= 60
    for seed in range(3):
        d = curve_graph(n, seed)
        result = order_cycle(d, cycle="half", rng=seed, c=NO_OUTLIERS)
        i, j = np.unravel_index(int(np.argmax(d)), d.shape)
        p = Problem(d, "half", (int(min(i, j)), int(max(i, j))))
        generator = np.random.default_rng(np.random.default_rng(seed).integers(2**63, size=1)[0])
        old = iterated_local_search(p, rng=generator)
        assert result.cost == pytest.approx(old.cost, abs=1e-12)


@pytest.mark.slow
def test_candidate_search_is_close_to_the_full_one_above_sixty():
    """On 80-node graphs the candidate-list search is within 1% of the full search."""
    for seed in range(2):
        p = problem(80, "half", seed)
        full = iterated_local_search(p, rng=np.random.default_rng(seed), kicks=40)
        sparse = sparse_local_search(p, rng=np.random.default_rng(seed))
        assert sparse.cost <= full.cost * 1.01


def test_progress_reports_often_and_cancel_stops_at_scale():
    """At 300 snapshots the search reports progress as it goes and Stop (Cancelled from
    progress) ends it at once (how often in seconds: benchmarks/bench_order_scale.py)."""
    d = curve_graph(300, 0)
    calls: list[tuple[int, int]] = []

    def progress(done: int, total: int) -> None:
        calls.append((done, total))
        assert 0 <= done <= total
        if len(calls) == 5:
            raise Cancelled("stop")

    with pytest.raises(Cancelled):
        order_cycle(d, rng=0, progress=progress)
    assert len(calls) == 5  # nothing ran on after the Stop
    assert [done for done, _ in calls] == sorted(done for done, _ in calls)


@pytest.mark.slow
def test_a_1500_snapshot_matrix_is_ordered_in_bounded_memory():
    """The case that died with MemoryError: 1500 x 1500 (few kicks, to stay quick)."""
    d = curve_graph(1500, 7)
    result = order_cycle(d, cycle="half", rng=0, budget=3, c=NO_OUTLIERS)
    assert len(result.order) >= 2
    assert result.order[0] in result.extremes and result.order[-1] in result.extremes


@pytest.mark.parametrize("cycle", ["half", "full", "auto"])
def test_order_cycle_above_sixty_keeps_every_constraint(cycle):
    """Forced extremes, a pinned order and exclusions hold on a 90-snapshot graph."""
    d = curve_graph(90, 11)
    pinned, excluded = [12, 40, 77], [3, 50]
    result = order_cycle(
        d, cycle=cycle, rng=1, extremes=(5, 60), pinned=pinned, excluded=excluded, budget=20
    )
    order = list(result.order)
    assert result.extremes == (5, 60)
    assert {5, 60, *pinned} <= set(order)
    assert not set(excluded) & set(order)
    assert len(set(order)) == len(order)
    if result.kind == "half":  # read with the pins forward, so either end may come first
        assert {order[0], order[-1]} == {5, 60}
    assert pinned_ok(order, pinned, result.kind)


def test_no_active_node_means_no_move():
    """Don't-look bits with nothing active (a kick that changed nothing): no move, no crash."""
    p = problem(70, "half", 1)
    graph = Graph.of(p, 6)
    path = random_path(p, np.random.default_rng(0), 6)
    nothing = np.zeros(p.size, dtype=bool)
    assert SparseNeighbourhood(graph, path, active=nothing).best_move() is None
    found, cost, _, _ = path_sparse.sparse_descend(graph, path, active=nothing)
    assert cost <= p.cost(path) and p.allows(found)


@pytest.mark.parametrize("seed", range(6))
def test_random_graphs_and_constraints_never_break_the_search(seed):
    """Uniform random weights (no structure) and curve graphs, random pins, both kinds."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(61, 110))
    if seed % 2:
        a = rng.random((n, n))
        d = a + a.T
        np.fill_diagonal(d, 0)
    else:
        d = curve_graph(n, seed)
    for kind in ("half", "full"):
        pins = tuple(int(v) for v in rng.choice(n, size=int(rng.integers(0, 4)), replace=False))
        i, j = np.unravel_index(int(np.argmax(d)), d.shape)
        ends = (int(min(i, j)), int(max(i, j)))
        pins = tuple(v for v in pins if v not in ends)
        p = Problem(d / d.max(), kind, ends, pins)  # type: ignore[arg-type]
        result = sparse_local_search(p, rng=rng, kicks=6)
        assert p.allows(result.path)
        assert result.cost == pytest.approx(p.cost(result.path))

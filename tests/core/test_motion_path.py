"""Motion path on matrices: cost (Eq. 2-5), outliers, extremes, optimizers, constraints."""

from __future__ import annotations

import itertools
import math
import statistics

import numpy as np
import pytest

from herdstudio.core.errors import OrderingError
from herdstudio.core.order.path.cost import batch_costs, path_cost, played_cost
from herdstudio.core.order.path.motion import order_cycle
from herdstudio.core.order.path.nodes import find_extremes, find_outliers
from herdstudio.core.order.path.sampling import (
    annealing_xu,
    random_search,
    sample_paths,
    xu_evaluations,
)
from herdstudio.core.order.path.search import Problem, count_paths, exhaustive, pinned_ok

NO_OUTLIERS = 1e9


def random_graph(n: int, seed: int) -> np.ndarray:
    """Half the seeds: uniform random weights; the others: distances of points in 4-D."""
    rng = np.random.default_rng(seed)
    if seed % 2:
        a = rng.random((n, n))
        d = a + a.T
    else:
        p = rng.normal(size=(n, 4))
        d = np.linalg.norm(p[:, None] - p[None], axis=2)
    np.fill_diagonal(d, 0)
    return d


def cost_by_hand(d: list[list[float]], path: tuple[int, ...], kind: str) -> float:
    """Eq. 2-5 written out with the statistics module (the test's own definition)."""
    steps = [d[a][b] for a, b in itertools.pairwise(path)]
    if kind == "full":
        steps.append(d[path[-1]][path[0]])
    pairs = [d[a][b] for a in path for b in path if a != b]
    cs = statistics.fmean(steps)
    cu = statistics.pvariance(steps)
    cd = statistics.fmean(pairs)
    return cs + 2.5 * cu + 0.5 * (1 - cd)


def brute_force(matrix: np.ndarray, kind: str) -> float:
    """The optimum over every path through the two farthest nodes, normalized by the max.

    Plain Python on the definitions: steps (with the closing one for a full cycle), their
    mean and population variance, the mean distance over ordered pairs of path nodes.
    """
    n = len(matrix)
    d = (matrix / matrix.max()).tolist()
    i, j = np.unravel_index(np.argmax(matrix), matrix.shape)
    e1, e2 = int(min(i, j)), int(max(i, j))
    inner = [v for v in range(n) if v not in (e1, e2)]
    best = math.inf
    for k in range(len(inner) + 1):
        for subset in itertools.combinations(inner, k):
            nodes = (e1, e2, *subset)
            if kind == "full" and len(nodes) < 3:
                continue
            pairs = sum(d[a][b] for a in nodes for b in nodes if a != b)
            distinction = pairs / (len(nodes) * (len(nodes) - 1))
            rest = (*subset, e2) if kind == "full" else subset
            for middle in itertools.permutations(rest):
                path = (e1, *middle) if kind == "full" else (e1, *middle, e2)
                steps = [d[a][b] for a, b in itertools.pairwise(path)]
                if kind == "full":
                    steps.append(d[path[-1]][path[0]])
                mean = sum(steps) / len(steps)
                variance = sum((s - mean) ** 2 for s in steps) / len(steps)
                best = min(best, mean + 2.5 * variance + 0.5 * (1 - distinction))
    return best


# --- cost -------------------------------------------------------------------------


def test_path_cost_terms_by_hand():
    d = np.array([[0, 0.5, 1.0], [0.5, 0, 0.25], [1.0, 0.25, 0]])
    half = path_cost(d, [0, 1, 2], "half")
    assert half.Cs == pytest.approx(0.375) and half.Cu == pytest.approx(0.015625)
    assert half.Cd == pytest.approx((0.5 + 1.0 + 0.25) / 3)
    assert half.cost == pytest.approx(0.375 + 2.5 * 0.015625 + 0.5 * (1 - half.Cd))
    full = path_cost(d, [0, 1, 2], "full")  # the closing step 2 -> 0 counts
    assert full.Cs == pytest.approx(1.75 / 3)
    assert full.Cu == pytest.approx(np.var([0.5, 0.25, 1.0]))


@pytest.mark.parametrize("kind", ["half", "full"])
def test_batch_costs_match_the_reference(kind):
    d = random_graph(9, 3)
    d /= d.max()
    problem = Problem(d, kind, find_extremes(d, range(9)))
    paths, lengths = sample_paths(problem, np.random.default_rng(0), 300)
    costs = batch_costs(d, paths, lengths, kind)
    for path, length, cost in zip(paths, lengths, costs, strict=True):
        assert cost == pytest.approx(path_cost(d, path[:length], kind).cost, abs=1e-12)
        assert cost == pytest.approx(cost_by_hand(d.tolist(), tuple(path[:length]), kind))


def test_played_cost_of_a_half_cycle_is_its_back_and_forth_loop():
    d = random_graph(6, 2)
    d /= d.max()
    path = [0, 3, 1, 5]
    loop = [0, 3, 1, 5, 1, 3]
    steps = [d[a, b] for a, b in zip(loop, loop[1:] + loop[:1], strict=True)]
    pairs = [d[a, b] for i, a in enumerate(loop) for j, b in enumerate(loop) if i != j]
    expected = np.mean(steps) + 2.5 * np.var(steps) + 0.5 * (1 - np.mean(pairs))
    assert played_cost(d, path, "half") == pytest.approx(expected)
    assert played_cost(d, path, "full") == path_cost(d, path, "full").cost


# --- exact optimum on small graphs ----------------------------------------------


@pytest.mark.parametrize("n", range(3, 10))
@pytest.mark.parametrize("kind", ["half", "full"])
def test_default_finds_the_brute_force_optimum(n, kind):
    for seed in range(12 if n < 8 else 4):
        d = random_graph(n, seed)
        result = order_cycle(d, cycle=kind, c=NO_OUTLIERS, rng=seed)
        assert result.kind == kind and len(result.order) >= (2 if kind == "half" else 3)
        assert result.cost == pytest.approx(brute_force(d, kind), abs=1e-12), (n, seed)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["half", "full"])
def test_default_is_exact_at_ten_snapshots(kind):
    """The largest size the default enumerates (kept snapshots <= 10) against brute force."""
    for seed in (0, 1) if kind == "half" else (0,):  # full: 4 s of brute force per graph
        d = random_graph(10, seed)
        result = order_cycle(d, cycle=kind, c=NO_OUTLIERS, rng=seed)
        assert result.cost == pytest.approx(brute_force(d, kind), abs=1e-12), seed


@pytest.mark.parametrize("kind", ["half", "full"])
def test_local_search_alone_reaches_the_optimum_on_small_graphs(kind):
    hits = 0
    for seed in range(10):
        d = random_graph(8, 100 + seed)
        exact = order_cycle(d, cycle=kind, c=NO_OUTLIERS, method="exhaustive")
        local = order_cycle(d, cycle=kind, c=NO_OUTLIERS, method="local", rng=seed)
        assert local.cost >= exact.cost - 1e-12
        hits += local.cost <= exact.cost + 1e-12
    assert hits >= 9


@pytest.mark.parametrize("n, kind", [(n, k) for n in range(3, 10) for k in ("half", "full")])
def test_count_paths_is_what_exhaustive_enumerates(n, kind):
    d = random_graph(n, 1)
    d /= d.max()
    result = exhaustive(Problem(d, kind, (0, 1)))
    assert result.evaluations == count_paths(n, kind)


# --- baselines and determinism ----------------------------------------------------


def test_xu_schedule_as_published():
    assert xu_evaluations(t0=50_000, k=500, factor=0.992, limit=0.01) == 1921 * 500 + 1


@pytest.mark.parametrize("kind", ["half", "full"])
def test_random_paths_follow_appendix_a(kind):
    d = random_graph(12, 4)
    e = find_extremes(d, range(12))
    problem = Problem(d / d.max(), kind, e)
    paths, lengths = sample_paths(problem, np.random.default_rng(1), 4000)
    shortest = 2 if kind == "half" else 3
    assert lengths.min() == shortest and lengths.max() == 12
    for path, length in zip(paths[:500], lengths[:500], strict=True):
        assert problem.allows(path[:length])
    slots = [list(p[:n]).index(e[1]) for p, n in zip(paths, lengths, strict=True) if n == 6]
    assert set(slots) == ({5} if kind == "half" else {1, 2, 3, 4, 5})


@pytest.mark.parametrize("method", ["default", "local", "random"])
def test_deterministic_for_a_seed(method):
    d = random_graph(16, 5)
    runs = [
        order_cycle(d, method=method, rng=7, budget=3000 if method == "random" else 10)
        for _ in range(2)
    ]
    assert runs[0].order == runs[1].order and runs[0].cost == runs[1].cost


def test_annealing_xu_keeps_the_best_path_seen():
    d = random_graph(10, 6)
    problem = Problem(d / d.max(), "half", find_extremes(d, range(10)))
    schedule = {"t0": 1.0, "k": 40, "factor": 0.8, "limit": 0.01}
    first = annealing_xu(problem, rng=np.random.default_rng(3), **schedule)
    again = annealing_xu(problem, rng=np.random.default_rng(3), **schedule)
    assert first == again
    assert first.evaluations == xu_evaluations(**schedule)
    assert first.cost == pytest.approx(problem.cost(first.path))
    many = random_search(problem, rng=np.random.default_rng(3), evaluations=first.evaluations)
    assert abs(many.cost - first.cost) < 0.2


def test_default_beats_the_baselines_on_thirty_nodes():
    d = random_graph(30, 8)
    default = order_cycle(d, cycle="full", rng=0)
    random = order_cycle(d, cycle="full", method="random", budget=20_000, rng=0)
    assert default.cost <= random.cost


# --- outliers, extremes, orientation ---------------------------------------------


def line(n: int, *, far: int | None = None) -> np.ndarray:
    x = np.arange(n, dtype=float)
    if far is not None:
        x[far] = 100.0
    return np.abs(x[:, None] - x[None, :])


def test_an_isolated_snapshot_is_an_outlier():
    d = np.abs(np.subtract.outer(np.r_[np.arange(9.0), 30.0], np.r_[np.arange(9.0), 30.0]))
    assert find_outliers(d, range(10)) == [9]
    result = order_cycle(d, cycle="half")
    assert result.outliers == (9,) and 9 not in result.order
    assert result.extremes == (0, 8)


def test_extremes_are_the_farthest_pair():
    d = line(6)
    assert find_extremes(d, range(6)) == (0, 5)
    assert find_extremes(d, [1, 2, 3]) == (1, 3)


def test_half_cycle_on_a_segment_and_auto_choice():
    rng = np.random.default_rng(0)
    shuffled = rng.permutation(8)
    d = line(8)[np.ix_(shuffled, shuffled)]
    result = order_cycle(d)
    assert result.kind == "half"
    recovered = [int(shuffled[i]) for i in result.order]
    assert recovered in (list(range(8)), list(range(8))[::-1])
    assert result.order[0] == result.extremes[0] and result.order[-1] == result.extremes[1]


def test_full_cycle_on_a_loop_and_auto_choice():
    t = np.arange(12) / 12 * 2 * np.pi
    points = np.column_stack([np.cos(t), np.sin(t)])
    shuffled = np.random.default_rng(1).permutation(12)
    d = np.linalg.norm(points[shuffled][:, None] - points[shuffled][None], axis=2)
    result = order_cycle(d)
    assert result.kind == "full" and len(result.order) == 12
    recovered = [int(shuffled[i]) for i in result.order]
    start = recovered.index(0)
    rotated = recovered[start:] + recovered[:start]
    assert rotated in (list(range(12)), [0, *range(11, 0, -1)])
    assert result.order[0] == min(result.order) and result.order[1] < result.order[-1]
    assert result.loop_costs["full"] < result.loop_costs["half"]


# --- constraints -------------------------------------------------------------------


def test_forced_extremes_are_the_ends_of_a_half_path():
    d = random_graph(12, 9)
    result = order_cycle(d, cycle="half", extremes=(4, 7), c=NO_OUTLIERS)
    assert result.extremes == (4, 7) and result.order[0] == 4 and result.order[-1] == 7


@pytest.mark.parametrize("kind", ["half", "full"])
@pytest.mark.parametrize("n", [7, 14])
def test_pinned_order_and_exclusions_are_respected(kind, n):
    d = random_graph(n, 11)
    e = find_extremes(d, range(n))
    free = [v for v in range(n) if v not in e]
    pinned, excluded = [free[2], free[0], free[3]], [free[1]]
    result = order_cycle(d, cycle=kind, pinned=pinned, excluded=excluded, rng=0)
    assert pinned_ok(result.order, pinned, kind)
    positions = [result.order.index(v) for v in pinned]
    if kind == "half":
        assert positions == sorted(positions)  # read forward
    else:
        assert result.order[0] == pinned[0] and positions == sorted(positions)
    assert free[1] not in result.order and free[1] not in result.outliers


@pytest.mark.parametrize("method", ["exhaustive", "local", "random"])
def test_every_optimizer_respects_the_pins(method):
    d = random_graph(9, 12)
    e = find_extremes(d, range(9))
    free = [v for v in range(9) if v not in e]
    pinned = (free[4], free[1], free[0])
    budget = 2000 if method == "random" else None
    result = order_cycle(d, cycle="full", method=method, pinned=pinned, budget=budget, rng=1)
    assert pinned_ok(result.order, pinned, "full")
    assert set(result.extremes) <= set(result.order)


def test_a_pinned_outlier_is_kept():
    d = np.abs(np.subtract.outer(np.r_[np.arange(9.0), 30.0], np.r_[np.arange(9.0), 30.0]))
    result = order_cycle(d, cycle="half", pinned=[9])
    assert 9 in result.order and result.outliers == ()


# --- bad input ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "matrix, message",
    [
        (np.zeros((3, 4)), "square"),
        (np.array([[0, 1, 2], [1, 0, 1], [3, 1, 0]], float), "not symmetric"),
        (np.array([[0, np.nan, 1], [np.nan, 0, 1], [1, 1, 0]]), "NaN"),
        (-line(4), "negative"),
        (line(2), "at least 3"),
        (np.zeros((5, 5)), "identical"),
        (np.array([["a"]]), "real numbers"),
    ],
)
def test_bad_matrices_are_refused(matrix, message):
    with pytest.raises(OrderingError, match=message):
        order_cycle(matrix)


def test_bad_constraints_are_refused():
    d = line(6)
    with pytest.raises(OrderingError, match="excluded but also pinned"):
        order_cycle(d, pinned=[2], excluded=[2])
    with pytest.raises(OrderingError, match="does not exist"):
        order_cycle(d, pinned=[9])
    with pytest.raises(OrderingError, match="at least 3 usable"):
        order_cycle(d, excluded=[0, 1, 2, 3])
    with pytest.raises(OrderingError, match="different"):
        order_cycle(d, extremes=(1, 1))
    with pytest.raises(OrderingError, match="between other pinned"):
        order_cycle(d, cycle="half", pinned=[2, 0, 3])
    with pytest.raises(OrderingError, match="unknown optimizer"):
        order_cycle(d, method="magic")

"""The exact score of a hand-made order (core.order.pinned)."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from herdstudio.core.errors import OrderingError
from herdstudio.core.order import ordering, pinned
from herdstudio.core.order.path.cost import path_cost
from herdstudio.core.pipeline import usable_distances
from herdstudio.core.project.disk.io import load_project

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "muybridge-gallop"


@pytest.fixture
def gallop():
    if not (EXAMPLE / "project.json").is_file():
        pytest.skip("examples/muybridge-gallop is not there")
    return load_project(EXAMPLE)


def _apply(project, order, kind, excluded=()):
    project = dataclasses.replace(
        project, constraints=dict(project.constraints), snapshots=dict(project.snapshots)
    )
    for sid in excluded:
        project.snapshots[sid] = dataclasses.replace(project.snapshots[sid], excluded=True)
    old = project.constraints.get("side")
    project.constraints["side"] = pinned.pinned_constraints(old, order, kind)
    return project


def _score(project, order, kind):
    """The order scored on the distances the pipeline calls usable."""
    distances = usable_distances(project, "side")
    return pinned.score_order(project, "side", order, kind, distances=distances)


def test_the_optimizers_own_order_scores_its_own_cost(gallop):
    cycle = gallop.cycles["side"]
    project = _apply(gallop, cycle.order, cycle.kind)
    scored = _score(project, cycle.order, cycle.kind)
    assert scored.cost == pytest.approx(cycle.cost, abs=1e-12)
    assert scored.terms == pytest.approx(cycle.terms)
    assert scored.inputs == ordering.cycle_inputs(project, "side")


def test_moving_an_extreme_of_a_full_cycle_scores_it(gallop):
    order = gallop.cycles["side"].order
    moved = (*order[1:3], order[0], *order[3:])
    project = _apply(gallop, moved, "full")
    scored = _score(project, moved, "full")
    d = project.distances["side"]
    index = [d.snapshot_ids.index(s) for s in moved]
    expected = path_cost(d.matrix / d.matrix.max(), index, "full").cost
    assert scored.order == moved and scored.cost == pytest.approx(expected)
    assert set(scored.extremes) <= set(moved)
    # and the optimizer, asked again under these pins, picks a full cycle rather than failing
    recomputed = ordering.compute_cycle(project, "side", distances=project.distances["side"])
    assert recomputed.kind == "full"


def test_a_half_cycle_takes_its_ends_as_extremes_and_leaving_one_out_works(gallop):
    order = gallop.cycles["side"].order[:6]
    moved = (order[2], order[0], order[1], *order[3:])
    project = _apply(gallop, moved, "half")
    scored = _score(project, moved, "half")
    assert scored.extremes == (moved[0], moved[-1])
    shorter = moved[:-1]
    project = _apply(project, shorter, "half", excluded=[moved[-1]])
    assert usable_distances(project, "side") is project.distances["side"]
    scored = _score(project, shorter, "half")
    assert scored.extremes == (shorter[0], shorter[-1]) and np.isfinite(scored.cost)
    assert ordering.compute_cycle(project, "side").extremes == scored.extremes


def test_stale_distances_and_bad_orders_are_refused(gallop):
    order = gallop.cycles["side"].order
    project = _apply(gallop, order, "full")
    with pytest.raises(OrderingError, match="at least 3"):
        _score(project, order[:2], "full")
    with pytest.raises(OrderingError, match="twice"):
        _score(project, (*order, order[0]), "full")
    flipped = dataclasses.replace(project.snapshots[order[0]], flipped=True)
    project.snapshots[order[0]] = flipped
    assert usable_distances(project, "side") is None
    with pytest.raises(OrderingError, match="out of date"):
        _score(project, order, "full")


def test_graph_layout_separates_nodes_that_mds_puts_on_top_of_each_other(gallop):
    from herdstudio.core.order.layout import classical_mds, separate_nodes

    matrix = gallop.distances["side"].matrix
    coords = classical_mds(matrix)
    fitted = coords / np.abs(coords).max()
    gap = 0.24

    def closest(xy):
        d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
        np.fill_diagonal(d, np.inf)
        return d.min()

    assert closest(fitted) < gap  # f01/f02 overlap in the plain MDS picture
    spread = separate_nodes(coords, min_gap=gap)
    assert closest(spread) >= gap * 0.99
    assert np.abs(spread).max() == pytest.approx(1.0)
    # far-apart nodes keep their MDS arrangement: the extremes stay the farthest pair
    far = np.unravel_index(
        np.argmax(np.linalg.norm(spread[:, None] - spread[None], axis=-1)), (12, 12)
    )
    assert set(far) == set(
        np.unravel_index(
            np.argmax(np.linalg.norm(fitted[:, None] - fitted[None], axis=-1)), (12, 12)
        )
    )
    twins = separate_nodes(np.zeros((3, 2)), min_gap=0.5)
    assert closest(twins) >= 0.499

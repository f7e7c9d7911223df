"""Motion path on projects and real silhouettes: a view's ordering steps, real cycles.

``ordering.compute_distances`` and ``compute_cycle`` on a small project of ellipses (their
fingerprints, exclusions and constraints), then ``order_cycle`` on real masks: the
Muybridge gallop recovered as a full cycle and COCO's elephants walking in a line. Kept
apart from ``test_motion_path`` (the search on distance matrices) because these tests
build projects and read ``shared_data`` rather than synthetic matrices.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from herdstudio.core.errors import OrderingError
from herdstudio.core.order import ordering
from herdstudio.core.order.path.motion import order_cycle
from herdstudio.core.project.model import OrderingConstraints, Project, Snapshot, View

# --- project steps ----------------------------------------------------------------


def ellipse_mask(a: int, b: int) -> np.ndarray:
    yy, xx = np.mgrid[: 2 * b + 3, : 2 * a + 3]
    return ((xx - a - 1) / a) ** 2 + ((yy - b - 1) / b) ** 2 <= 1


def small_project(count: int = 6) -> Project:
    project = Project(views={"side": View(id="side", image="/nonexistent.png")})
    for i in range(count):
        mask = ellipse_mask(30, 8 + 3 * i)
        h, w = mask.shape
        snap = Snapshot(id=f"s{i}", view="side", mask=mask, bbox=(10 * i, 0, w, h))
        project.snapshots[snap.id] = snap
    return project


def test_compute_distances_and_cycle_of_a_project():
    project = small_project()
    distances = ordering.compute_distances(project, "side")
    assert distances.snapshot_ids == tuple(f"s{i}" for i in range(6))
    assert distances.inputs == ordering.distances_inputs(project, "side")
    project.distances["side"] = distances
    cycle = ordering.compute_cycle(project, "side")
    assert cycle.kind == "half" and cycle.order in (
        tuple(f"s{i}" for i in range(6)),
        tuple(f"s{i}" for i in range(5, -1, -1)),
    )
    assert cycle.inputs == ordering.cycle_inputs(project, "side")
    assert set(cycle.terms) == {"Cs", "Cu", "Cd"}


def test_fingerprints_follow_what_matters():
    project = small_project()
    d0, c0 = ordering.distances_inputs(project, "side"), ordering.cycle_inputs(project, "side")
    project.snapshots["s2"] = replace(project.snapshots["s2"], flipped=True)
    d1 = ordering.distances_inputs(project, "side")
    assert d1 != d0
    project.snapshots["s3"] = replace(project.snapshots["s3"], excluded=True)
    assert ordering.distances_inputs(project, "side") != d1
    project = small_project()
    project.parameters = replace(project.parameters, lambda1=1.0)
    assert ordering.distances_inputs(project, "side") == d0
    assert ordering.cycle_inputs(project, "side") != c0
    project = small_project()
    project.constraints["side"] = OrderingConstraints(pinned=("s1",))
    assert ordering.cycle_inputs(project, "side") != c0
    project.snapshots["s0"] = replace(project.snapshots["s0"], name="renamed")
    assert ordering.distances_inputs(project, "side") == d0


def test_excluded_snapshots_are_left_out_and_constraints_checked():
    project = small_project()
    project.snapshots["s1"] = replace(project.snapshots["s1"], excluded=True)
    distances = ordering.compute_distances(project, "side")
    assert "s1" not in distances.snapshot_ids
    project.constraints["side"] = OrderingConstraints(pinned=("s1",))
    with pytest.raises(OrderingError, match="pinned snapshot 's1' is excluded"):
        ordering.compute_cycle(project, "side")
    project.constraints["side"] = OrderingConstraints(extremes=("s0", "s9"))
    with pytest.raises(OrderingError, match="extreme snapshot 's9' is not in"):
        ordering.compute_cycle(project, "side")
    project.constraints["side"] = OrderingConstraints(extremes=("s4", "s2"))
    cycle = ordering.compute_cycle(project, "side")
    assert cycle.extremes == ("s4", "s2") and cycle.order[0] == "s4"


def test_too_few_snapshots_in_a_view():
    with pytest.raises(OrderingError, match="cut out at least 3"):
        ordering.compute_distances(small_project(2), "side")


# --- real data ---------------------------------------------------------------------


def forward_share(order: list[int], period: int) -> float:
    """Share of the cycle's steps going forward by less than half the period (either way)."""
    steps = [(b - a) % period for a, b in zip(order, order[1:] + order[:1], strict=True)]
    forward = sum(0 < s < period / 2 for s in steps)
    return max(forward, len(steps) - forward) / len(steps)


def test_muybridge_gallop_is_recovered_as_a_full_cycle(shared_data):
    from herdstudio.core.order.shape_context import distance_matrix
    from herdstudio.core.project.disk.imageio import load_mask

    files = sorted((shared_data / "muybridge" / "gallop-horse-cutout").glob("horse_*.png"))
    shuffle = np.random.default_rng(0).permutation(len(files))
    matrix = distance_matrix([load_mask(files[i]) for i in shuffle])
    result = order_cycle(matrix, cycle="full", rng=0)
    truth = [int(shuffle[i]) for i in result.order]
    assert len(truth) >= 10
    assert forward_share(truth, len(files)) == 1.0


def coco_masks(shared_data, image_id: int, category: int) -> list[np.ndarray]:
    """The image's instances of one category as masks, left to right (polygons filled)."""
    import json

    import cv2

    document = json.loads(
        (shared_data / "coco-herds" / "coco-instances" / "instances_train2017.json").read_text()
    )
    annotations = [
        a
        for a in document["annotations"]
        if a["image_id"] == image_id and a["category_id"] == category
    ]
    masks = []
    for a in sorted(annotations, key=lambda a: a["bbox"][0]):
        x, y, w, h = a["bbox"]
        canvas = np.zeros((int(h) + 3, int(w) + 3), dtype=np.uint8)
        for polygon in a["segmentation"]:
            points = np.asarray(polygon).reshape(-1, 2) - [int(x), int(y)]
            cv2.fillPoly(canvas, [np.round(points * 16).astype(np.int32)], 1, shift=4)
        masks.append(canvas > 0)
    return masks


def test_coco_elephants_walking_in_a_line(shared_data):
    """COCO 597 (licence: no derivatives, so only read here): seven elephants in side view."""
    from herdstudio.core.order.shape_context import distance_matrix

    masks = coco_masks(shared_data, 597, 22)
    assert len(masks) == 7
    matrix = distance_matrix(masks)
    result = order_cycle(matrix, rng=0)
    assert len(result.order) + len(result.outliers) <= 7 and len(result.order) >= 5
    assert result.order == order_cycle(matrix, rng=0).order

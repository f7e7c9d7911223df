"""Shape contexts and Eq. 1: exact against a plain reference, batched, threaded, invariant."""

from __future__ import annotations

import csv
import warnings

import cv2
import numpy as np
import pytest

from herdstudio.core.cut.contours import sample_contour
from herdstudio.core.errors import Cancelled, MaskError, OrderingError
from herdstudio.core.order import pairwise, point_costs
from herdstudio.core.order import shape_context as sc
from herdstudio.core.project.disk.imageio import load_mask


def ellipse(a: float, b: float, angle: float = 0.0, size: int = 120) -> np.ndarray:
    mask = np.zeros((size, size), dtype=np.uint8)
    cv2.ellipse(mask, (size // 2, size // 2), (int(a), int(b)), angle, 0, 360, 1, -1)
    return mask.astype(bool)


def blob(rng: np.random.Generator, size: int = 96) -> np.ndarray:
    """A random star-shaped silhouette."""
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    radius = 30 + sum(rng.normal(0, 4) * np.cos(k * t + rng.uniform(0, 6)) for k in range(1, 6))
    points = np.column_stack([size / 2 + radius * np.cos(t), size / 2 + radius * np.sin(t)])
    mask = np.zeros((size, size), dtype=np.uint8)
    cv2.fillPoly(mask, [np.round(points).astype(np.int32)], 1)
    return mask.astype(bool)


def reference_eq1(f: np.ndarray, h: np.ndarray, cost: str) -> float:
    """Eq. 1 with a per-pair loop over explicit differences (no GEMM tricks)."""
    c = np.empty((len(f), len(h)))
    for i in range(len(f)):
        diff = f[i][None, :] - h
        if cost == "euclidean":
            c[i] = np.sqrt((diff**2).sum(axis=1))
        elif cost == "hellinger":
            c[i] = np.sqrt(((np.sqrt(f[i])[None, :] - np.sqrt(h)) ** 2).sum(axis=1))
        else:
            total = f[i][None, :] + h
            c[i] = 0.5 * np.where(total > 0, diff**2 / np.where(total > 0, total, 1), 0).sum(axis=1)
    return c.min(axis=1).mean() + c.min(axis=0).mean()


def test_eq1_by_hand():
    f = np.array([[1.0, 0.0], [0.0, 1.0]])
    h = np.array([[1.0, 0.0], [1.0, 1.0], [3.0, 0.0]])
    # f -> h: 0 and 1; mean 0.5.  h -> f: 0, 1, 2; mean 1.
    assert point_costs.shape_distance(f, h) == pytest.approx(1.5)
    assert point_costs.shape_distance(h, f) == pytest.approx(1.5)


def test_counts_are_log_polar_histograms_of_the_other_points(rng):
    points = rng.normal(size=(50, 2))
    counts = sc.shape_context_counts(points)
    assert counts.shape == (50, 60) and counts.dtype == np.int32
    assert counts.sum(axis=1).max() <= 49
    radius = np.hypot(*(points[:, None] - points[None]).transpose(2, 0, 1))
    mean = radius.sum() / (50 * 49)
    inside = ((radius / mean) < 2).sum(axis=1) - 1  # minus the point itself
    assert np.array_equal(counts.sum(axis=1), inside)
    hist = sc.shape_contexts(points)
    assert np.allclose(hist, counts / 49)


def test_counts_are_translation_and_scale_invariant(rng):
    points = rng.uniform(0, 100, size=(80, 2))
    a = sc.shape_context_counts(points)
    b = sc.shape_context_counts(points * 3.7 + [12.5, -40.0])
    assert (a == b).mean() > 0.999


def test_rotation_invariance_is_an_option(rng):
    t = np.linspace(0, 2 * np.pi, 100, endpoint=False)
    points = np.column_stack([40 * np.cos(t) + 5 * np.cos(3 * t), 20 * np.sin(t)])
    turn = np.array([[0.0, -1.0], [1.0, 0.0]])
    rotated = points @ turn.T
    plain = sc.shape_context_counts(points), sc.shape_context_counts(rotated)
    options = {"rotation_invariant": True}
    invariant = (
        sc.shape_context_counts(points, **options),
        sc.shape_context_counts(rotated, **options),
    )
    assert (invariant[0] == invariant[1]).mean() > 0.98
    assert (plain[0] == plain[1]).mean() < 0.9


@pytest.mark.parametrize("cost", sc.COSTS)
def test_counts_matrix_is_eq1_exactly(cost, rng):
    masks = [blob(rng) for _ in range(6)]
    points = np.array([sample_contour(m, 40).points_xy for m in masks])
    counts = sc.shape_context_counts(points)
    hist = counts / 39
    matrix = sc.counts_matrix(counts, cost=cost, block_points=90, workers=2)
    for i in range(6):
        for j in range(6):
            expected = 0.0 if i == j else reference_eq1(hist[i], hist[j], cost)
            assert matrix[i, j] == pytest.approx(expected, abs=1e-12)
    assert np.array_equal(matrix, matrix.T)


def test_blocks_and_threads_do_not_change_the_result(rng):
    counts = sc.shape_context_counts(rng.normal(size=(23, 30, 2)))
    one = sc.counts_matrix(counts, workers=1)
    many = sc.counts_matrix(counts, workers=2, block_points=70)
    assert np.allclose(one, many, rtol=0, atol=1e-14)


def test_identical_shapes_are_at_distance_zero():
    mask = ellipse(40, 20)
    matrix = sc.distance_matrix([mask, mask.copy(), ellipse(40, 25)])
    assert matrix[0, 1] == 0.0 and matrix[0, 2] > 0


def test_distance_follows_shape_change():
    masks = [ellipse(45, b) for b in (10, 16, 22, 30, 40)]
    matrix = sc.distance_matrix(masks)
    row = matrix[0]
    assert np.all(np.diff(row) > 0)


def test_progress_reaches_the_pair_count_and_can_cancel(rng):
    counts = sc.shape_context_counts(rng.normal(size=(30, 20, 2)))
    seen = []
    sc.counts_matrix(counts, block_points=100, progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (435, 435) and len(seen) > 3

    def stop(done: int, total: int) -> None:
        raise Cancelled("stop")

    with pytest.raises(Cancelled):
        sc.counts_matrix(counts, block_points=100, progress=stop)


def test_a_bad_mask_is_named():
    with pytest.raises(MaskError, match="horse_2.png: the mask is empty"):
        sc.distance_matrix(
            [ellipse(30, 10), np.zeros((20, 20), bool)], names=["horse_1.png", "horse_2.png"]
        )


def test_opencv_method_runs_on_the_same_points():
    masks = [ellipse(40, b) for b in (12, 20, 35)]
    matrix = sc.distance_matrix(masks, method="opencv", n_points=40)
    assert matrix.shape == (3, 3) and np.allclose(matrix, matrix.T)
    assert np.all(np.diag(matrix) == 0) and matrix[0, 2] > 0


def test_opencv_failures_are_reported(monkeypatch):
    class Broken:
        def setRotationInvariant(self, value):  # noqa: N802 - OpenCV's name
            pass

        def computeDistance(self, a, b):  # noqa: N802 - OpenCV's name
            raise cv2.error("bad contour")

    monkeypatch.setattr(pairwise.cv2, "createShapeContextDistanceExtractor", Broken)
    with pytest.raises(OrderingError, match="OpenCV's shape context failed on a and b"):
        sc.distance_matrix([ellipse(30, 10), ellipse(30, 20)], method="opencv", names=["a", "b"])


def test_unknown_options_are_refused():
    with pytest.raises(ValueError, match="shape method"):
        sc.distance_matrix([ellipse(30, 10)] * 2, method="nope")
    with pytest.raises(ValueError, match="shape cost"):
        sc.distance_matrix([ellipse(30, 10)] * 2, cost="nope")


def test_mpeg7_nearest_neighbours_share_the_class(shared_data):
    folder = shared_data / "mpeg7-dev"
    with open(folder / "labels.csv") as handle:
        rows = [r for r in csv.DictReader(handle) if int(r["instance"]) <= 5]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        matrix = sc.distance_matrix([load_mask(folder / "shapes" / r["file"]) for r in rows])
    labels = np.array([r["class"] for r in rows])
    np.fill_diagonal(matrix, np.inf)
    assert len(rows) == 50
    assert (labels[matrix.argmin(axis=1)] == labels).mean() >= 0.45  # chance: 4 / 49

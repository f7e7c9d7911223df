"""Contours: the pieces' outer boundaries, resampled evenly by arc length."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from herdstudio.core.cut.contours import (
    MIN_PIXELS,
    resample_closed,
    resample_pieces,
    sample_contour,
)
from herdstudio.core.errors import MaskError


def disk(size: int = 101, radius: float = 40.0, center: tuple[float, float] = (50, 50)):
    yy, xx = np.mgrid[:size, :size]
    return (xx - center[0]) ** 2 + (yy - center[1]) ** 2 <= radius**2


def test_disk_points_lie_on_the_circle_evenly_spaced():
    contour = sample_contour(disk(), 100)
    points = contour.points_xy
    assert points.shape == (100, 2)
    radii = np.hypot(points[:, 0] - 50, points[:, 1] - 50)
    assert np.all(np.abs(radii - 40) < 1.5)
    gaps = np.hypot(*np.diff(np.vstack([points, points[:1]]), axis=0).T)
    assert gaps.std() < 0.05 * gaps.mean()
    assert contour.pieces == 1 and contour.dropped_pixels == 0
    assert abs(contour.perimeter - 2 * np.pi * 40) < 0.1 * 2 * np.pi * 40


def test_points_are_x_y():
    mask = np.zeros((40, 200), dtype=bool)
    mask[10:30, 20:180] = True  # wide: x spans more than y
    points = sample_contour(mask, 64).points_xy
    assert np.ptp(points[:, 0]) > 150 and np.ptp(points[:, 1]) < 25
    assert points[:, 0].min() >= 19 and points[:, 1].max() <= 30


def test_holes_are_ignored():
    ring = disk(radius=40) & ~disk(radius=20)
    a = sample_contour(ring, 80).points_xy
    b = sample_contour(disk(radius=40), 80).points_xy
    assert np.allclose(a, b)


def test_every_sizeable_piece_is_kept_for_the_shape_without_a_warning():
    mask = disk(radius=30, size=200, center=(60, 60))
    mask |= disk(radius=15, size=200, center=(160, 160))  # a split-off part: 20% of the mask
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        contour = sample_contour(mask, 60, name="snap.png")
    assert contour.pieces == 2 and contour.dropped_pixels == 0
    points = contour.points_xy
    far = points[:, 0] > 100
    assert 15 <= far.sum() <= 25  # points shared by outline length: 15 / 45 of 60
    radii = np.hypot(points[far, 0] - 160, points[far, 1] - 160)
    assert np.all(np.abs(radii - 15) < 1.5)
    assert abs(contour.perimeter - 2 * np.pi * 45) < 0.1 * 2 * np.pi * 45


def test_specks_are_left_out():
    mask = disk(radius=30, size=200, center=(60, 60))
    mask[180:182, 180:182] = True  # 4 pixels, far under MIN_PIECE_SHARE
    contour = sample_contour(mask, 50)
    assert contour.pieces == 2 and contour.dropped_pixels == 4
    assert contour.points_xy[:, 0].max() < 100


def test_a_single_piece_does_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sample_contour(disk(), 30)


def test_a_piece_touching_the_border_is_closed():
    mask = np.ones((20, 30), dtype=bool)
    points = sample_contour(mask, 40).points_xy
    assert points[:, 0].min() == 0 and points[:, 0].max() == 29
    assert points[:, 1].min() == 0 and points[:, 1].max() == 19


@pytest.mark.parametrize(
    "mask, message",
    [
        (np.zeros((10, 10), dtype=bool), "empty"),
        (np.eye(10, dtype=bool)[:3, :3] | False, "too small"),
        (np.pad(np.ones((3, 3), dtype=bool), 2), "too small"),
    ],
)
def test_empty_or_tiny_masks_are_refused(mask, message):
    with pytest.raises(MaskError, match=message):
        sample_contour(mask, 20, name="m.png")


def test_the_smallest_accepted_mask():
    mask = np.pad(np.ones((4, 4), dtype=bool), 2)
    assert mask.sum() == MIN_PIXELS
    assert sample_contour(mask, 20).points_xy.shape == (20, 2)


def test_resample_closed_includes_the_closing_segment():
    square = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], dtype=float)
    points, perimeter = resample_closed(square, 8)
    assert perimeter == 40
    assert np.allclose(
        points, [[0, 0], [5, 0], [10, 0], [10, 5], [10, 10], [5, 10], [0, 10], [0, 5]]
    )


def test_not_a_2d_mask():
    with pytest.raises(MaskError, match="2-D"):
        sample_contour(np.ones((3, 3, 3), dtype=bool), 10)


def test_fewer_points_than_pieces_go_to_the_longest_pieces():
    square = lambda x, side: np.array(  # noqa: E731 - a closed square outline
        [[x, 0], [x + side, 0], [x + side, side], [x, side]], float
    )
    pieces = [square(0, 2), square(10, 8), square(30, 1), square(40, 5)]
    points, total = resample_pieces(pieces, 2)
    assert points.shape == (2, 2)
    assert 10 <= points[0, 0] <= 18 and 40 <= points[1, 0] <= 45  # the two longest, in order
    assert total == pytest.approx(4 * (2 + 8 + 1 + 5))

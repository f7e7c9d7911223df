"""In-betweens: premultiplied cross-dissolve and the thin-plate-spline contour morph."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from herdstudio.core.animate.morph import Morph, align_cyclic, cross_dissolve, inbetween
from herdstudio.core.errors import HerdstudioError


def disc(cx: float, cy: float, r: float, color=(200, 40, 40), size=(60, 100)) -> np.ndarray:
    rgba = np.zeros((*size, 4), np.uint8)
    cv2.circle(rgba, (round(cx), round(cy)), round(r), (*color, 255), -1)
    return rgba


def centroid(rgba: np.ndarray) -> np.ndarray:
    ys, xs = np.nonzero(rgba[..., 3] > 127)
    return np.array([xs.mean(), ys.mean()])


def test_dissolve_ends_and_middle():
    a, b = disc(30, 30, 10), disc(70, 30, 10, color=(20, 20, 220))
    assert np.array_equal(cross_dissolve(a, b, 0), a)
    assert np.array_equal(cross_dissolve(a, b, 1), b)
    mid = cross_dissolve(a, b, 0.5)
    assert mid[30, 30, 3] == 128 and mid[30, 70, 3] == 128


def test_dissolve_with_transparency_keeps_the_color():
    a = disc(50, 30, 20)
    empty = np.zeros_like(a)
    half = cross_dissolve(a, empty, 0.5)
    assert tuple(half[30, 50]) == (200, 40, 40, 128)  # not darkened toward black


def test_align_cyclic_recovers_the_start_point():
    angles = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    ring = np.column_stack([np.cos(angles) * 10 + 50, np.sin(angles) * 5 + 20])
    shifted = np.roll(ring, 7, axis=0) + [30, 0]
    assert np.allclose(align_cyclic(ring, shifted), ring + [30, 0])


def test_morph_moves_the_shape_instead_of_double_exposing_it():
    a, b = disc(25, 30, 12), disc(75, 30, 12)
    morph = Morph(a, b)
    assert morph.matched
    assert np.array_equal(morph.at(0), a) and np.array_equal(morph.at(1), b)
    mid = morph.at(0.5)
    assert np.allclose(centroid(mid), [50, 30], atol=2)
    opaque = (mid[..., 3] > 127).sum()
    assert opaque == pytest.approx((a[..., 3] > 127).sum(), rel=0.15)
    # a dissolve instead shows two half-transparent discs and nothing opaque
    assert (cross_dissolve(a, b, 0.5)[..., 3] > 200).sum() == 0
    quarter = morph.at(0.25)
    assert np.allclose(centroid(quarter), [37.5, 30], atol=2)


def test_morph_falls_back_to_a_dissolve_without_an_outline():
    a, empty = disc(30, 30, 10), np.zeros((60, 100, 4), np.uint8)
    morph = Morph(a, empty)
    assert not morph.matched
    assert np.array_equal(morph.at(0.5), cross_dissolve(a, empty, 0.5))


def test_inbetween_dispatch_and_errors():
    a, b = disc(30, 30, 10), disc(60, 30, 10)
    assert np.array_equal(inbetween(a, b, 0.3), cross_dissolve(a, b, 0.3))
    assert inbetween(a, b, 0.3, method="morph").shape == a.shape
    with pytest.raises(HerdstudioError, match="unknown in-between"):
        inbetween(a, b, 0.3, method="swirl")  # type: ignore[arg-type]
    with pytest.raises(HerdstudioError, match="one size"):
        cross_dissolve(a, a[:10], 0.5)

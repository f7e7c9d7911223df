"""Corrections that cost less: the edge-snapping lasso, region strokes, local refines."""

from __future__ import annotations

import numpy as np
import pytest
from factories.cut_photos import disc_photo, leg_photo

from herdstudio.core.cut import segmentation as seg
from herdstudio.core.cut.snapping import outline, snap_lasso, snap_stroke
from herdstudio.core.cut.strokes import Stroke, polygon_mask, stroke_footprint


def iou(a, b):
    return float((a & b).sum() / max(1, (a | b).sum()))


def test_the_lasso_follows_the_edge_between_few_clicks():
    image, truth = disc_photo()
    angles = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    clicks = np.stack([80.5 + 41 * np.cos(angles), 70.5 + 41 * np.sin(angles)], axis=1)
    straight = polygon_mask(clicks, truth.shape)
    path = snap_lasso(image, clicks)
    snapped = polygon_mask(path, truth.shape)
    assert iou(snapped, truth) > 0.95 > iou(straight, truth) + 0.05
    centre = np.array([80.5, 70.5])
    radii = np.linalg.norm(path - centre, axis=1)  # the path runs along the disc's rim
    assert np.abs(radii - 40).max() < 3


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_region_stroke_along_a_thin_leg_claims_the_leg(seed):
    image, leg = leg_photo(seed)
    along = np.array([[60.5, 62.5], [60.5, 108.5]])
    stroke = Stroke(along, 1.5, "fg")
    mask, (x, y, w, h) = snap_stroke(image, stroke)
    claimed = np.zeros(leg.shape, bool)
    claimed[y : y + h, x : x + w] = mask
    leg_part = leg.copy()
    leg_part[:62], leg_part[110:] = False, False  # the part of the leg the stroke runs along
    disc = stroke_footprint(leg.shape, [stroke])
    assert (claimed & leg_part).sum() > 0.9 * leg_part.sum()
    assert (disc & leg_part).sum() < 0.6 * leg_part.sum()  # the plain brush: a thin line
    assert (claimed & ~leg).sum() < 0.1 * leg.sum()  # and not the grass beside it
    as_polygon = polygon_mask(outline(mask, (x, y, w, h)), leg.shape)  # the GUI's hand edit
    assert np.array_equal(as_polygon, claimed) or iou(as_polygon, claimed) > 0.97


def test_a_refine_never_undoes_an_earlier_strokes_region():
    image, truth = disc_photo(2)
    rect = (30, 20, 100, 100)
    first = seg.grabcut(image, rect)
    patch = Stroke(np.array([[60.5, 50.5], [70.5, 55.5]]), 6, "probable_bg")
    one = seg.grabcut(image, rect, strokes=[patch], previous=first)
    region = one.full_mask() != first.full_mask()  # what the first stroke changed
    far = Stroke(np.array([[110.5, 100.5]]), 3, "probable_fg")
    two = seg.grabcut(image, rect, strokes=[patch, far], previous=one)
    assert np.array_equal(two.full_mask()[region], one.full_mask()[region])

"""Bone ellipses, rasterisation, IoU (Eq. 6) and the working canvas."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from herdstudio.core.errors import MaskError
from herdstudio.core.pose.kinematics import Placement, skeleton_2d
from herdstudio.core.pose.outline import bone_ellipses
from herdstudio.core.pose.render import WorkingCanvas, ellipse_polygons, iou, render_skeleton
from herdstudio.core.pose.template_json import load_template, template_from_json

STICK = template_from_json(
    {
        "name": "stick",
        "joints": [
            {"name": "root"},
            {"name": "tip", "parent": "root", "offset": [2.0, 0.0, 0.0], "width": 0.5},
        ],
    }
)


def test_one_bone_is_an_ellipse_of_its_length_and_width():
    mask = render_skeleton(STICK, None, "side", Placement(40, 50, 40), (100, 140))
    y, x = np.mgrid[:100, :140]
    reference = ((x - 80) / 40) ** 2 + ((y - 50) / 10) ** 2 <= 1  # pixel centres inside
    assert iou(mask, reference) > 0.95
    assert mask.sum() == pytest.approx(math.pi * 40 * 10, rel=0.03)


def test_a_bone_seen_end_on_is_a_disc_not_a_line():
    centres, axes, _ = bone_ellipses(STICK, skeleton_2d(STICK, None, "front"))
    assert axes[1] == pytest.approx([0.25, 0.25])  # half the width both ways
    mask = render_skeleton(STICK, None, "front", Placement(50, 50, 40), (100, 100))
    assert mask.sum() == pytest.approx(math.pi * 10 * 10, rel=0.05)


def test_polygon_area_matches_the_ellipse():
    polygon = ellipse_polygons(np.array([[0.0, 0.0]]), np.array([[3.0, 1.0]]), np.array([0.4]))
    assert cv2.contourArea(polygon[0].astype(np.float32)) == pytest.approx(3 * math.pi, rel=1e-3)


def test_iou():
    a = np.zeros((10, 10), bool)
    b = np.zeros((10, 10), bool)
    a[:, :5] = True
    b[:, 2:6] = True
    assert iou(a, b) == pytest.approx(30 / 60)
    assert iou(a, a) == 1.0
    assert iou(np.zeros((3, 3), bool), np.zeros((3, 3), bool)) == 0.0


def test_working_canvas_maps_placements_both_ways():
    template = load_template("horse")
    truth = Placement(300, 210, 90)
    mask = render_skeleton(template, None, "side", truth, (420, 600))
    canvas = WorkingCanvas.from_mask(mask, side=160)
    assert max(canvas.target.shape) == 160
    back = canvas.to_mask(canvas.to_canvas(truth))
    assert (back.tx, back.ty, back.scale) == pytest.approx((truth.tx, truth.ty, truth.scale))
    small = render_skeleton(template, None, "side", canvas.to_canvas(truth), canvas.target.shape)
    assert iou(small, canvas.target > 0) > 0.93


def test_working_canvas_refuses_empty_masks():
    with pytest.raises(MaskError, match="empty"):
        WorkingCanvas.from_mask(np.zeros((20, 20), bool))
    with pytest.raises(MaskError, match="2-D"):
        WorkingCanvas.from_mask(np.ones((2, 2, 2), bool))

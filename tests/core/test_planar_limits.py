"""Joint limits of oblique views: each named view's range, foreshortened, and their union."""

from __future__ import annotations

import math

import pytest

from herdstudio.core.pose.planar import joint_limits
from herdstudio.core.pose.template_json import load_template
from herdstudio.core.pose.view_axes import axis_about_vertical

DOG = load_template("dog")


def _degrees(axis, joint: str) -> tuple[float, float]:
    lo, hi = joint_limits(DOG, axis)
    j = DOG.index(joint)
    return math.degrees(lo[j]), math.degrees(hi[j])


@pytest.mark.parametrize("view", ["side", "top", "front"])
def test_a_named_view_keeps_its_own_limits(view):
    for joint in DOG.joints:
        if view in joint.limits:
            assert _degrees(view, joint.name) == pytest.approx(joint.limits[view])


def test_an_oblique_view_sees_each_named_range_foreshortened():
    rear_three_quarter = axis_about_vertical(-60)  # 30 degrees off the rear, 60 off the side
    lo, hi = _degrees(rear_three_quarter, "shoulder_r")  # side +-50, front +-15
    side = math.degrees(math.atan(math.tan(math.radians(50)) * math.cos(math.radians(60))))
    assert (lo, hi) == pytest.approx((-side, side))  # the stride, not the front's +-15
    assert 30 < side < 31
    lo, hi = _degrees(axis_about_vertical(45), "wrist_r")  # side [-120, 20]
    assert lo == pytest.approx(
        math.degrees(math.atan2(-math.sin(math.radians(120)) * 0.5**0.5, -0.5))
    )

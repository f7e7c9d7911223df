"""Linking two views' cycles (report §4.1, Eq. 7-8), alone and at the project level."""

from __future__ import annotations

import math

import numpy as np
import pytest

from herdstudio.core.errors import LinkError
from herdstudio.core.pose import posing
from herdstudio.core.pose.kinematics import quat_about
from herdstudio.core.pose.linking import (
    full_cycle,
    link_cycles,
    mirror_half,
    pose_distances,
    resample_cycle,
    resample_positions,
)
from herdstudio.core.project.model import Cycle, Project, Snapshot, View

Z = np.array([0.0, 0.0, 1.0])


def _cycle(length: int, joints: int = 3, phase: float = 0.0) -> np.ndarray:
    """A smooth closed cycle of poses: joint k swings by sin(2 pi t + k)."""
    t = np.arange(length) / length
    return np.array(
        [
            [quat_about(Z, 0.8 * math.sin(2 * math.pi * (ti + phase) + k)) for k in range(joints)]
            for ti in t
        ]
    )


def test_mirror_half_goes_there_and_back_without_repeating_the_ends():
    assert mirror_half(["a", "b", "c", "d"]) == ["a", "b", "c", "d", "c", "b"]
    assert mirror_half(["a", "b"]) == ["a", "b"]
    assert mirror_half(["a"]) == ["a"]
    assert full_cycle(["a", "b", "c"], "full") == ["a", "b", "c"]
    with pytest.raises(LinkError):
        full_cycle(["a"], "loop")


def test_resampling_keeps_equal_lengths_and_slerps_between_frames():
    poses = _cycle(6)
    np.testing.assert_allclose(resample_cycle(poses, 6), poses)
    double = resample_cycle(poses, 12)
    np.testing.assert_allclose(double[::2], poses, atol=1e-12)
    midpoint = double[1, 0]
    angle_a = 2 * math.atan2(poses[0, 0, 3], poses[0, 0, 0])
    angle_b = 2 * math.atan2(poses[1, 0, 3], poses[1, 0, 0])
    assert 2 * math.atan2(midpoint[3], midpoint[0]) == pytest.approx((angle_a + angle_b) / 2)
    np.testing.assert_allclose(resample_positions(4, 6), [0, 2 / 3, 4 / 3, 2, 8 / 3, 10 / 3])


def test_eq8_distance_is_zero_for_equal_and_sign_flipped_quaternions():
    a = _cycle(4)
    distances = pose_distances(a, -a)
    np.testing.assert_allclose(np.diag(distances), 0.0, atol=1e-12)
    half_turn = np.array([[quat_about(Z, math.pi)]])
    identity = np.array([[[1.0, 0.0, 0.0, 0.0]]])
    assert pose_distances(identity, half_turn)[0, 0] == pytest.approx(1.0)


@pytest.mark.parametrize("shift", [0, 3, 7])
def test_a_shifted_copy_gives_back_its_shift(shift):
    a = _cycle(10)
    b = np.roll(a, -shift, axis=0)  # b[k] = a[k + shift]: a[i] pairs with b[i - shift]
    result = link_cycles(a, b)
    assert not result.reversed
    assert result.shift == (-shift) % 10
    assert result.costs[result.shift] == pytest.approx(0.0, abs=1e-9)
    assert len(result.costs) == 10 and result.length == 10
    assert all(b_index == (i - shift) % 10 for i, b_index in result.pairs)


@pytest.mark.parametrize("shift", [2, 5])
def test_a_shifted_reversed_copy_gives_back_shift_and_direction(shift):
    a = _cycle(12)
    b = np.array([a[(shift - k) % 12] for k in range(12)])  # b[k] = a[shift - k]
    result = link_cycles(a, b)
    assert result.reversed
    assert result.shift == shift
    assert result.costs[shift] == pytest.approx(0.0, abs=1e-9)
    for i, k in result.pairs:
        np.testing.assert_allclose(np.abs(np.sum(a[i] * b[k], axis=1)), 1.0, atol=1e-9)


def test_cycles_of_different_lengths_are_resampled_and_aligned():
    a = _cycle(12)
    b = np.roll(_cycle(8), -2, axis=0)  # a quarter of a cycle ahead, 8 frames long
    result = link_cycles(a, b)
    assert result.length == 12
    assert not result.reversed
    assert result.shift == 9  # -1/4 of 12 frames
    assert result.costs[result.shift] < 0.05 * np.median(result.costs)


def test_a_half_cycle_is_mirrored_before_linking():
    half = _cycle(10)[:6]  # a -> b, played back and forth
    full = np.array(mirror_half(list(half)))
    result = link_cycles(half, np.roll(full, -4, axis=0), kind_a="half")
    assert result.length == 10
    assert result.costs[result.shift] == pytest.approx(0.0, abs=1e-9)


def test_mismatched_cycles_are_refused():
    with pytest.raises(LinkError, match="same joints"):
        link_cycles(_cycle(4, joints=3), _cycle(4, joints=2))
    with pytest.raises(LinkError, match="empty"):
        link_cycles(np.zeros((0, 3, 4)), _cycle(4))


# --- project level ----------------------------------------------------------------------------


def _project(poses_by_view: dict[str, np.ndarray], kinds: dict[str, str]) -> Project:
    project = Project()
    names = ["pelvis", "hip_r", "stifle_r"]
    for view_id, poses in poses_by_view.items():
        project.views[view_id] = View(
            view_id, f"/photos/{view_id}.png", axis=view_id, template="horse"
        )
        order = []
        for k, pose in enumerate(poses):
            sid = f"{view_id}{k:02d}"
            project.snapshots[sid] = Snapshot(sid, view_id, np.ones((4, 4), bool), (0, 0, 4, 4))
            project.fits[sid] = _fit(sid, dict(zip(names, map(tuple, pose), strict=True)))
            order.append(sid)
        project.cycles[view_id] = Cycle(
            view_id, tuple(order), kinds[view_id], 0.0, {}, (), (order[0], order[-1]), "x"
        )
    return project


def _fit(sid, pose):
    from herdstudio.core.project.model import Fit

    return Fit(sid, "horse", pose, {"tx": 0, "ty": 0, "scale": 1, "flip": 0.0}, 0.9, "in")


def test_compute_link_on_a_project():
    a = _cycle(8)
    project = _project({"side": a, "top": np.roll(a, -3, axis=0)}, {"side": "full", "top": "full"})
    link = posing.compute_link(project)
    assert link.views == ("side", "top")
    assert link.shift == 5 and not link.reversed
    assert len(link.costs) == 8 and len(link.pairs) == 8
    assert link.inputs == posing.link_inputs(project)
    sid = project.cycles["top"].order[0]
    moved = dict(project.fits[sid].pose, hip_r=(1.0, 0.0, 0.0, 0.0))
    project.fits[sid] = _fit(sid, moved)
    assert posing.link_inputs(project) != link.inputs  # a hand edit makes the link stale


def test_compute_link_says_what_is_missing():
    a = _cycle(6)
    project = _project({"side": a}, {"side": "full"})
    with pytest.raises(LinkError, match="two views"):
        posing.compute_link(project)
    project = _project({"side": a, "top": a}, {"side": "full", "top": "half"})
    del project.cycles["top"]
    with pytest.raises(LinkError, match="top have no motion cycle"):
        posing.compute_link(project)
    project = _project({"side": a, "top": a}, {"side": "full", "top": "full"})
    del project.fits["top02"]
    with pytest.raises(LinkError, match="top02 have no fitted skeleton"):
        posing.compute_link(project)

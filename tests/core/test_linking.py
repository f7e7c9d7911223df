"""Linking two views' cycles (report §4.1, Eq. 7-8), alone and at the project level."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from factories.project_samples import sample_project, write_photos

from herdstudio.core.errors import LinkError
from herdstudio.core.pose import link_step
from herdstudio.core.pose.kinematics import forward_kinematics
from herdstudio.core.pose.linking import (
    ViewCycle,
    link_cycles,
    link_observables,
    link_views,
)
from herdstudio.core.pose.linking_cost import (
    link_confidence,
    pick_shift,
    pose_distances,
    shift_pairs,
)
from herdstudio.core.pose.linking_cycle import (
    full_cycle,
    mirror_half,
    resample_cycle,
    resample_positions,
)
from herdstudio.core.pose.linking_shared import (
    body_length,
    bone_observables,
    compared_direction,
    observables,
    shared_direction,
)
from herdstudio.core.pose.quaternions import quat_about
from herdstudio.core.pose.template_json import load_template
from herdstudio.core.pose.view_axes import view_basis
from herdstudio.core.project.disk.io import load_project, save_project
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
    link = link_step.compute_link(project)
    assert link.views == ("side", "top")
    assert link.shift == 5 and not link.reversed
    assert len(link.costs) == 8 and len(link.pairs) == 8
    assert link.inputs == link_step.link_inputs(project)
    sid = project.cycles["top"].order[0]
    moved = dict(project.fits[sid].pose, hip_r=(1.0, 0.0, 0.0, 0.0))
    project.fits[sid] = _fit(sid, moved)
    assert link_step.link_inputs(project) != link.inputs  # a hand edit makes the link stale


def test_compute_link_says_what_is_missing():
    a = _cycle(6)
    project = _project({"side": a}, {"side": "full"})
    with pytest.raises(LinkError, match="two views"):
        link_step.compute_link(project)
    project = _project({"side": a, "top": a}, {"side": "full", "top": "half"})
    del project.cycles["top"]
    with pytest.raises(LinkError, match="top have no motion cycle"):
        link_step.compute_link(project)
    project = _project({"side": a, "top": a}, {"side": "full", "top": "full"})
    del project.fits["top02"]
    with pytest.raises(LinkError, match="top02 have no fitted skeleton"):
        link_step.compute_link(project)


# --- the shared-observable link (issue 12) ----------------------------------------------------


def _goose_cycle(axis, sign=1.0, length=12, *, start=0.0, backwards=False, lag=1.2):
    """In-plane poses of a right-wing beat: shoulder and (lagging) wrist swing by sin(phase)."""
    from herdstudio.core.pose.fitting import angles_pose

    template = load_template("goose")
    poses = []
    for k in range(length):
        phase = 2 * math.pi * (start + (-k if backwards else k) / length)
        angles = {"shoulder_r": sign * 20 * math.sin(phase)}
        if lag is not None:
            angles["wrist_r"] = sign * 25 * math.sin(phase - lag)
        poses.append(angles_pose(template, angles, axis))
    return ViewCycle(template, axis, poses)


def test_the_sign_of_a_bend_seen_from_the_top_changes_the_shared_link_not_eq8():
    # Seen from the side the wing swings about z; from the top, about y. The sign of the
    # top-view bend decides which way the wing tip moves along x, which both views see.
    side = _goose_cycle("side")
    plus, minus = _goose_cycle("top", +1.0), _goose_cycle("top", -1.0)
    shared_plus, shared_minus = link_views(side, plus), link_views(side, minus)
    assert shared_plus.method == shared_minus.method == "shared"
    assert shared_plus.direction is not None and abs(shared_plus.direction[0]) == 1.0
    assert not np.allclose(shared_plus.costs_forward, shared_minus.costs_forward, rtol=0.1)
    assert {shared_plus.shift, shared_minus.shift} == {0, 6}  # half a cycle apart
    assert not shared_plus.ambiguous and not shared_minus.ambiguous
    report_plus = link_views(side, plus, method="report")
    report_minus = link_views(side, minus, method="report")
    np.testing.assert_allclose(report_plus.costs_forward, report_minus.costs_forward)
    assert report_plus.costs_forward[0] == pytest.approx(report_plus.costs_forward[6])
    assert report_plus.ambiguous  # Eq. 8 cannot tell the two apart, and says so


@pytest.mark.parametrize("shift", [0, 3, 7, 11])
@pytest.mark.parametrize("backwards", [False, True])
def test_cycles_of_8_and_12_frames_link_after_resampling(shift, backwards):
    side = _goose_cycle("side", -1.0, length=12)
    top = _goose_cycle("top", +1.0, length=8, start=shift / 12, backwards=backwards)
    result = link_views(side, top)
    assert result.length == 12 and len(result.costs_forward) == len(result.costs_reversed) == 12
    assert result.reversed == backwards
    assert result.shift == (shift if backwards else -shift % 12)
    assert not result.ambiguous


def test_a_symmetric_motion_is_reported_as_ambiguous():
    # One joint swinging by a pure sine: played backwards it is the same motion half a
    # cycle later, so the direction cannot be told from the views.
    side = _goose_cycle("side", -1.0, lag=None)
    top = _goose_cycle("top", +1.0, start=0.25, lag=None)
    result = link_views(side, top)
    assert result.ambiguous and result.confidence < 0.05
    assert min(result.costs_forward) == pytest.approx(min(result.costs_reversed), abs=1e-9)


def test_parallel_axes_fall_back_to_eq8_and_shared_is_refused_there():
    side = _goose_cycle("side", -1.0)
    other = ViewCycle(side.template, (0.1, 0.0, 1.0), side.poses)
    assert shared_direction("side", (0.1, 0.0, 1.0)) is None
    assert link_views(side, other).method == "report"
    with pytest.raises(LinkError, match="parallel"):
        link_views(side, other, method="shared")
    with pytest.raises(LinkError, match="unknown link method"):
        link_views(side, other, method="best")
    np.testing.assert_allclose(shared_direction("side", "front"), [0.0, 1.0, 0.0])


def test_a_mirrored_half_cycle_does_not_count_the_other_direction_as_a_rival():
    values = np.linspace(0.0, 1.0, 7)[:, None] ** np.array([[1.0, 2.0]])  # a -> b
    result = link_observables(values, values, kind_a="half", kind_b="half")
    assert result.shift == 0 and not result.reversed and not result.ambiguous
    assert link_confidence(np.array([1.0, 2, 3, 4]), np.array([1.0, 2, 3, 4]), 0, False) == 0.0


def test_the_project_link_stores_method_both_directions_and_confidence():
    a = _cycle(8)
    project = _project({"side": a, "top": np.roll(a, -3, axis=0)}, {"side": "full", "top": "full"})
    link = link_step.compute_link(project, method="report")
    assert link.method == "report" and link.shift == 5
    assert len(link.costs_forward) == len(link.costs_reversed) == 8
    assert link.confidence is not None and 0.0 <= link.confidence <= 1.0
    assert link_step.compute_link(project).method == "shared"


def test_a_saved_link_keeps_method_costs_and_confidence_and_old_files_still_load(tmp_path):
    project = sample_project(write_photos(tmp_path / "photos"))
    project.link = replace(
        project.link,
        method="shared",
        costs_forward=(0.5, 0.25, 1.0),
        costs_reversed=(0.7, 0.6, 0.9),
        confidence=0.4,
        ambiguous=False,
    )
    folder = save_project(project, tmp_path / "p.herd")
    link = load_project(folder).link
    assert (link.method, link.confidence, link.ambiguous) == ("shared", 0.4, False)
    assert link.costs_forward == (0.5, 0.25, 1.0) and link.costs_reversed == (0.7, 0.6, 0.9)
    document = json.loads((folder / "project.json").read_text())
    for key in ("method", "costs_forward", "costs_reversed", "confidence", "ambiguous"):
        del document["results"]["link"][key]  # as saved before issue 12
    (folder / "project.json").write_text(json.dumps(document))
    old = load_project(folder).link
    assert (old.method, old.confidence, old.ambiguous, old.costs_reversed) == (
        "report",
        None,
        False,
        (),
    )


def test_pick_shift_sets_pairs_and_costs_of_the_chosen_direction():
    a = _cycle(8)
    project = _project({"side": a, "top": np.roll(a, -3, axis=0)}, {"side": "full", "top": "full"})
    link = link_step.compute_link(project)
    picked = pick_shift(link, 2, True)
    assert picked.pairs == shift_pairs(8, 2, True) and picked.pairs[3] == (3, 7)
    assert picked.costs == link.costs_reversed and picked.confidence is None
    assert picked.inputs == link.inputs and picked.method == link.method
    with pytest.raises(LinkError, match="outside"):
        pick_shift(link, 8, False)
    old = replace(link, costs_forward=(), costs_reversed=())
    with pytest.raises(LinkError, match="other direction"):
        pick_shift(old, 1, not link.reversed)
    assert pick_shift(old, 1, link.reversed).costs == link.costs


def test_two_level_views_that_both_see_the_body_length_compare_along_it():
    np.testing.assert_allclose(compared_direction("side", "top"), [-1.0, 0.0, 0.0])
    np.testing.assert_allclose(compared_direction("side", "front"), [0.0, 1.0, 0.0])
    front_three_quarter = (math.sin(math.radians(45)), 0.0, math.cos(math.radians(45)))
    rear_three_quarter = (-math.sin(math.radians(60)), 0.0, math.cos(math.radians(60)))
    np.testing.assert_allclose(
        shared_direction(front_three_quarter, rear_three_quarter), [0, -1, 0]
    )
    np.testing.assert_allclose(
        compared_direction(front_three_quarter, rear_three_quarter), [1.0, 0.0, 0.0]
    )
    assert compared_direction("side", (0.1, 0.0, 1.0)) is None
    # a view 80 degrees round from the side sees too little of the body's length
    nearly_front = (math.sin(math.radians(80)), 0.0, math.cos(math.radians(80)))
    np.testing.assert_allclose(compared_direction("side", nearly_front), [0.0, 1.0, 0.0], atol=1e-9)


def test_a_direction_leaning_out_of_the_picture_is_read_from_its_foreshortening():
    goose = load_template("goose")
    oblique = (math.sin(math.radians(60)), 0.0, math.cos(math.radians(60)))
    x = np.array([1.0, 0.0, 0.0])
    joints = ["wing_tip_r", "toe_l"]
    seen = observables(goose, [{}], x, joints, oblique)[0]
    truth = observables(goose, [{}], x, joints, "side")[0]
    lateral = forward_kinematics(goose)[[goose.index(n) for n in joints], 2]
    right_z = view_basis(oblique).right[2]
    # u = x cos + z (right . z): read back as x plus the lateral leak z (right . z) / cos
    leak = lateral * right_z / 0.5 / body_length(goose)
    np.testing.assert_allclose(seen, truth + leak, atol=1e-9)


def test_bone_observables_read_where_the_silhouette_is_not_where_the_fit_put_the_bone():
    from herdstudio.core.pose.fitting import angles_pose
    from herdstudio.core.pose.kinematics import Placement
    from herdstudio.core.pose.render import render_skeleton

    goose = load_template("goose")
    placement = Placement(200.0, 220.0, 300.0)
    swung = angles_pose(goose, {"shoulder_r": -35.0, "shoulder_l": -35.0}, "side")
    mask = render_skeleton(goose, swung, "side", placement, (420, 480))
    x = np.array([1.0, 0.0, 0.0])
    wing = [goose.index(n) for n in ("elbow_r", "wrist_r", "wing_tip_r")]
    truth = bone_observables(goose, swung, placement, mask, "side", x, wing)
    at_rest = bone_observables(goose, {}, placement, mask, "side", x, wing)
    fitted_rest = observables(goose, [{}], x, ["elbow_r", "wrist_r", "wing_tip_r"], "side")[0]
    np.testing.assert_allclose(at_rest, truth, atol=0.03)  # the pixels, not the bone
    assert np.abs(truth - fitted_rest).max() > 0.1  # where the rest-pose bones would put them
    empty = bone_observables(goose, {}, placement, np.zeros((4, 4), bool), "side", x, wing)
    assert np.all(np.isfinite(empty))  # no pixel: the fitted midpoints

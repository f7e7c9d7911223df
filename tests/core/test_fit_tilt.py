"""Foreshortening in the fit (``fit.tilt``): bones leaning out of the picture tilt out of it."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from factories.link_synth import goose, render_view  # noqa: E402

from herdstudio.core.pose.compose import combine_rotations, compose_rotations  # noqa: E402
from herdstudio.core.pose.fit.tilt import (  # noqa: E402
    _global_rotations,
    tilt_groups,
    tilt_joints,
    tilted_chain,
)
from herdstudio.core.pose.fitting import fit_pose  # noqa: E402
from herdstudio.core.pose.kinematics import forward_kinematics, global_rotations, skeleton_2d  # noqa: E402
from herdstudio.core.pose.planar import PlanarChain  # noqa: E402
from herdstudio.core.pose.quaternions import quat_about  # noqa: E402

X = np.array([1.0, 0.0, 0.0])


def test_only_bones_leaning_out_of_the_picture_may_tilt():
    template = goose()

    def names(axis):
        chain = PlanarChain(template, axis)
        return {template.names[j] for j in tilt_joints(chain, list(range(len(template.names))))}

    assert {"shoulder_r", "elbow_r", "wrist_l"} <= names("side")
    assert not {"hip_r", "ankle_r", "shoulder_r"} & names("front")  # legs and wings in plane
    assert "ankle_r" not in names("top")  # a shank seen end-on has no direction to tilt


def test_a_tilt_shortens_the_bone_in_the_picture_without_turning_it():
    template = goose()
    chain = PlanarChain(template, "side")
    theta = np.zeros(len(template.names))
    theta[template.index("neck_1")] = 0.3
    np.testing.assert_allclose(
        _global_rotations(chain, theta), global_rotations(template, chain.pose(theta)), atol=1e-9
    )
    j, c = template.index("shoulder_r"), template.index("elbow_r")
    before = chain.positions(theta)
    for delta in (0.3, -0.3):
        tilted = tilted_chain(chain, theta, {j: delta})
        after = tilted.positions(np.zeros(len(theta)))
        bone_before, bone_after = before[c] - before[j], after[c] - after[j]
        cross = bone_before[0] * bone_after[1] - bone_before[1] * bone_after[0]
        assert abs(cross) < 1e-9  # the same direction in the picture
        assert tilted.tilts[j] == pytest.approx(delta)
        # and the stored pose draws what the chain says
        np.testing.assert_allclose(
            skeleton_2d(template, tilted.pose(np.zeros(len(theta))), "side"), after, atol=1e-9
        )
    lengths = [
        np.linalg.norm(
            np.subtract(*tilted_chain(chain, theta, {j: d}).positions(theta * 0)[[c, j]])
        )
        for d in (0.3, -0.3)
    ]
    assert min(lengths) < np.linalg.norm(before[c] - before[j]) < max(lengths)


def test_mirror_pairs_tilt_as_mirror_images():
    template = goose()
    for axis, sign in (("side", -1.0), ("top", 1.0)):
        chain = PlanarChain(template, axis)
        groups = tilt_groups(chain, tilt_joints(chain, list(range(len(template.names)))))
        pair = next(g for g in groups if template.index("shoulder_r") in g)
        assert pair[template.index("shoulder_l")] == sign


@pytest.mark.slow
def test_a_foreshortened_bone_is_fitted_shorter_not_turned():
    """Both wings rolled 25 degrees about the body axis: in the side view they are shorter
    (they swing out of the picture); the fit tilts them instead of turning them."""
    template = goose()
    roll = math.radians(25)
    pose = {"shoulder_r": tuple(quat_about(X, roll)), "shoulder_l": tuple(quat_about(X, -roll))}
    mask = render_view(template, pose, "side")
    truth = forward_kinematics(template, pose)
    tip = template.index("wing_tip_r")

    def tip_error(result):
        got = forward_kinematics(template, result.pose)
        return float(np.linalg.norm((got[tip] - got[0]) - (truth[tip] - truth[0])))

    tilted = fit_pose(template, mask, axis="side", rng=0)
    planar = fit_pose(template, mask, axis="side", rng=0, foreshorten=False)
    assert tilted.iou > planar.iou + 0.05
    # shorter: the wing tilted out of the picture the way it rolled (-x is the tilt axis)
    assert tilted.tilts["shoulder_r"] == pytest.approx(-25, abs=10)
    # not turned: no bend of the wing in the picture stands in for the shortening
    wing = ("shoulder_r", "elbow_r", "wrist_r")
    assert max(abs(tilted.angles[n]) for n in wing) < 10 < max(abs(planar.angles[n]) for n in wing)
    assert tip_error(tilted) < 0.3 * tip_error(planar)


def test_combining_two_views_counts_a_turn_both_see_once():
    side, front = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    in_plane = (quat_about(side, 0.2)[None], quat_about(front, -0.3)[None])
    weights = np.array([[0.5], [0.5]])
    # in-plane fits of joints that cannot tilt: the product, to first order
    combined = combine_rotations(*in_plane, (side, front), np.zeros((2, 1)))
    np.testing.assert_allclose(combined, compose_rotations(*in_plane), atol=0.02)
    # a flap about x: the front sees it in its plane, the side as a tilt about x
    flap = quat_about(front, 0.4)[None]
    np.testing.assert_allclose(combine_rotations(flap, flap, (side, front), weights), flap)
    # the top and the side both see it as a tilt: averaged, not doubled
    top = np.array([0.0, 1.0, 0.0])
    half = quat_about(front, 0.3)[None]
    got = combine_rotations(flap, half, (side, top), weights)
    np.testing.assert_allclose(got, quat_about(front, 0.35)[None], atol=1e-9)
    # where no bone may tilt, each view gives only its own axis' turn
    planar = combine_rotations(flap, in_plane[1], (side, front), np.zeros((2, 1)))
    np.testing.assert_allclose(planar, in_plane[1], atol=1e-5)


def test_a_view_seeing_a_bone_at_full_length_weighs_against_turning_it_out_of_its_plane():
    from herdstudio.core.pose.compose import FLAT_WEIGHT, tilt_weights

    template = goose()
    side, top = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    weights = np.array([tilt_weights(template, a) for a in ("side", "top")])
    pelvis, wing = template.index("pelvis"), template.index("shoulder_r")
    assert weights[0, pelvis] == FLAT_WEIGHT  # the side sees the body at full length
    assert 0.0 < weights[0, wing] < FLAT_WEIGHT  # and the wing leaning towards it tilted
    # the top turns the pelvis about its axis; the side saw the body unturned: a compromise
    turn = np.array([quat_about(top, 0.6), quat_about(top, 0.6)])
    rest = np.tile([1.0, 0.0, 0.0, 0.0], (2, 1))
    got = combine_rotations(rest, turn, (side, top), weights[:, [pelvis, pelvis]])
    expected = quat_about(top, 0.6 / (1.0 + FLAT_WEIGHT))
    np.testing.assert_allclose(got[0], expected, atol=1e-5)
    # without that evidence (weight 0) the top's turn would be taken whole
    alone = combine_rotations(rest, turn, (side, top), np.zeros((2, 2)))
    np.testing.assert_allclose(alone[0], quat_about(top, 0.6), atol=1e-5)

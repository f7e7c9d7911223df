"""Quaternions, projection bases, forward kinematics and the in-plane parameterisation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from herdstudio.core.errors import FitError
from herdstudio.core.pose.kinematics import Placement, skeleton_2d
from herdstudio.core.pose.outline import initial_placement
from herdstudio.core.pose.planar import PlanarChain, joint_limits
from herdstudio.core.pose.quaternions import (
    quat_about,
    quat_multiply,
    quat_to_matrix,
    slerp,
    twist_angle,
)
from herdstudio.core.pose.render import render_skeleton
from herdstudio.core.pose.template_json import load_template
from herdstudio.core.pose.view_axes import view_basis

AXES = ["side", "top", "front", (0.3, 0.5, 0.8), (0.0, -1.0, 0.0), (-1.0, 0.2, 0.1)]


def _random_unit(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def test_quaternion_product_matches_matrix_product(rng):
    a, b = _random_unit(rng), _random_unit(rng)
    np.testing.assert_allclose(
        quat_to_matrix(quat_multiply(a, b)), quat_to_matrix(a) @ quat_to_matrix(b), atol=1e-12
    )


def test_quat_about_turns_counter_clockwise():
    rotation = quat_to_matrix(quat_about(np.array([0.0, 0.0, 1.0]), math.pi / 2))
    np.testing.assert_allclose(rotation @ [1, 0, 0], [0, 1, 0], atol=1e-12)


def test_twist_angle_and_slerp(rng):
    axis = np.array([0.0, 1.0, 0.0])
    assert twist_angle(quat_about(axis, 0.7), axis) == pytest.approx(0.7)
    a, b = quat_about(axis, 0.2), quat_about(axis, 1.0)
    np.testing.assert_allclose(slerp(a, b, 0.5), quat_about(axis, 0.6), atol=1e-12)
    np.testing.assert_allclose(slerp(a, -b, 0.0), a, atol=1e-12)  # shorter arc, either sign
    q = _random_unit(rng)
    assert abs(np.dot(slerp(q, q, 0.3), q)) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("axis", "right", "up"),
    [
        ("side", [1, 0, 0], [0, 1, 0]),
        ("top", [1, 0, 0], [0, 0, -1]),
        ("front", [0, 0, -1], [0, 1, 0]),
    ],
)
def test_named_view_bases(axis, right, up):
    basis = view_basis(axis)
    np.testing.assert_allclose(basis.right, right, atol=1e-12)
    np.testing.assert_allclose(basis.up, up, atol=1e-12)


@pytest.mark.parametrize("axis", AXES)
def test_every_basis_is_right_handed_and_orthonormal(axis):
    basis = view_basis(axis)
    frame = np.stack([basis.right, basis.up, basis.axis])
    np.testing.assert_allclose(frame @ frame.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(np.cross(basis.axis, basis.right), basis.up, atol=1e-12)


@pytest.mark.parametrize("axis", [(0, 0, 0), (math.nan, 0, 1), "diagonal", (1, 2)])
def test_bad_view_axes_raise_fit_error(axis):
    with pytest.raises(FitError):
        view_basis(axis)


@pytest.mark.parametrize("axis", AXES)
@pytest.mark.parametrize("name", ["horse", "goose"])
def test_planar_chain_equals_projected_3d_kinematics(name, axis, rng):
    """Angles about the view axis in the parent frame: FK then projection is the planar chain."""
    template = load_template(name)
    chain = PlanarChain(template, axis)
    theta = rng.uniform(-1.0, 1.0, len(template.names))
    np.testing.assert_allclose(
        chain.positions(theta), skeleton_2d(template, chain.pose(theta), axis), atol=1e-9
    )


@pytest.mark.parametrize("axis", ["side", (0.3, 0.5, 0.8)])
def test_planar_chain_from_an_out_of_plane_base_pose(axis, rng):
    template = load_template("quadruped")
    base = {n: tuple(_random_unit(rng) * [1, 0.3, 0.3, 0.3]) for n in template.names}
    chain = PlanarChain(template, axis, base)
    np.testing.assert_allclose(
        chain.positions(np.zeros(len(template.names))),
        skeleton_2d(template, base, axis),
        atol=1e-9,
    )
    theta = rng.uniform(-0.8, 0.8, len(template.names))
    np.testing.assert_allclose(
        chain.positions(theta), skeleton_2d(template, chain.pose(theta), axis), atol=1e-9
    )


def test_in_plane_angles_read_back_from_a_pose(rng):
    template = load_template("horse")
    chain = PlanarChain(template, "side")
    theta = rng.uniform(-0.5, 0.5, len(template.names))
    again = PlanarChain(template, "side", chain.pose(theta))
    np.testing.assert_allclose(again.base_angles, theta, atol=1e-9)


def test_limits_follow_the_view_and_flip_for_the_opposite_side():
    template = load_template("horse")
    knee = template.index("knee_r")
    lo, hi = joint_limits(template, "side")
    assert (math.degrees(lo[knee]), math.degrees(hi[knee])) == pytest.approx((-130, 15))
    lo, hi = joint_limits(template, (0, 0, -1))
    assert (math.degrees(lo[knee]), math.degrees(hi[knee])) == pytest.approx((-15, 130))
    lo, hi = joint_limits(template, "top")
    assert (math.degrees(lo[knee]), math.degrees(hi[knee])) == pytest.approx((-15, 15))
    assert np.isinf(joint_limits(template, "side")[0][template.index("muzzle")])


def test_placement_maps_model_up_to_image_up_and_flips():
    placement = Placement(100, 50, 10)
    np.testing.assert_allclose(placement.apply([[1, 1]]), [[110, 40]])
    np.testing.assert_allclose(Placement(100, 50, 10, True).apply([[1, 1]]), [[90, 40]])
    assert Placement.from_dict(placement.as_dict()) == placement
    with pytest.raises(FitError):
        Placement.from_dict({"tx": 1})


@pytest.mark.parametrize("flip", [False, True])
def test_initial_placement_centres_the_skeleton_on_the_silhouette(flip):
    template = load_template("horse")
    truth = Placement(180, 120, 60, flip)
    mask = render_skeleton(template, None, "side", truth, (260, 360))
    guess = initial_placement(mask, template, "side", flip=flip)
    assert guess.scale == pytest.approx(60, rel=0.1)
    assert abs(guess.tx - 180) < 12 and abs(guess.ty - 120) < 12
    with pytest.raises(FitError, match="empty"):
        initial_placement(np.zeros((5, 5), bool), template, "side")

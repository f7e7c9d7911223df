"""Heading: a herd where half the animals are mirrored ends up facing one way, and no
fit faces backwards from its (possibly flipped) snapshot."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from herdstudio.core.pose import facing_vote, heading, posing
from herdstudio.core.pose.fitting import angles_pose
from herdstudio.core.pose.kinematics import Placement
from herdstudio.core.pose.render import render_skeleton
from herdstudio.core.pose.template_json import load_template
from herdstudio.core.project.model import Project, Snapshot, View

LEGS = ("stifle_r", "stifle_l", "elbow_r", "elbow_l", "hock_r", "knee_r")


def mirrored_herd(n: int = 6, seed: int = 4) -> tuple[Project, dict[str, str]]:
    """``n`` horses in random leg poses, every other one drawn facing left."""
    rng = np.random.default_rng(seed)
    template = load_template("horse")
    project = Project()
    project.views["side"] = View("side", "missing.png", "side", "horse")
    truth = {}
    for k in range(n):
        pose = angles_pose(template, {j: float(rng.uniform(-25, 25)) for j in LEGS}, "side")
        left = k % 2 == 1
        scale = float(rng.uniform(14, 22))  # 40-70 px animals, like COCO 597
        mask = render_skeleton(template, pose, "side", Placement(60, 55, scale, left), (110, 120))
        sid = f"h{k + 1:02d}"
        project.snapshots[sid] = Snapshot(sid, "side", mask, (k * 130, 0, 120, 110))
        truth[sid] = "left" if left else "right"
    return project, truth


def test_each_silhouette_gets_its_own_heading():
    project, truth = mirrored_herd()
    estimate = heading.compute_heading(project, "side")
    assert dict(estimate.snapshots) == truth
    assert estimate.facing in ("left", "right")
    assert all(0.0 <= c <= 1.0 for c in estimate.confidence.values())


@pytest.mark.slow
def test_half_mirrored_herd_faces_one_way_and_no_fit_faces_backwards():
    project, truth = mirrored_herd()
    estimate = heading.compute_heading(project, "side")
    flipped = heading.apply_heading(project, estimate)
    herd = estimate.facing
    assert sorted(flipped) == sorted(s for s, f in truth.items() if f != herd)
    # every oriented mask now faces the herd: one heading for the whole view
    assert all(project.snapshots[s].flipped == (f != herd) for s, f in truth.items())
    assert posing.view_flip(project, "side") == (herd == "left")
    for sid, facing in truth.items():
        fit = posing.compute_fit(project, sid)
        # in photo pixels the skeleton faces the way the drawn animal really faces
        assert bool(fit.placement["flip"]) == (facing == "left"), sid
        assert fit.iou > 0.6


def test_a_users_flip_survives_a_refreshed_estimate():
    project, truth = mirrored_herd(4)
    estimate = heading.compute_heading(project, "side")
    heading.apply_heading(project, estimate)
    sid = "h01"
    user = not project.snapshots[sid].flipped
    project.snapshots[sid] = dataclasses.replace(project.snapshots[sid], flipped=user)
    again = heading.compute_heading(project, "side")
    assert heading.apply_heading(project, again, estimate) == []
    assert project.snapshots[sid].flipped == user
    assert heading.snapshot_heading(project, sid).startswith(truth[sid])


def test_best_facings_follow_the_pairs_for_large_herds_too():
    truth = np.array([1, -1] * 10, float)  # 20 snapshots: the iterative path
    pairs = 0.1 * np.outer(truth, truth)
    np.fill_diagonal(pairs, 0.0)
    own = 0.5 * truth
    own[:3] = -own[:3]  # three whose own evidence is wrong
    assert np.array_equal(facing_vote.best_facings(own, pairs), truth)
    assert np.array_equal(facing_vote.best_facings(own[:8], pairs[:8, :8]), truth[:8])

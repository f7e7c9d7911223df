"""Project-level fits: photo placements, fingerprints, hand edits, refits, templates."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from herdstudio.core.errors import FitError, TemplateError
from herdstudio.core.pose import hand_edits, posing
from herdstudio.core.pose.kinematics import Placement
from herdstudio.core.pose.render import iou, render_skeleton
from herdstudio.core.pose.template_json import load_template, template_to_json
from herdstudio.core.project.model import Parameters, Project, Snapshot, View

BBOX = (500, 300, 360, 240)


def _project(flipped: bool) -> Project:
    """One side view and one horse snapshot cut from a 1200x800 photo at BBOX."""
    template = load_template("horse")
    x, y, w, h = BBOX
    photo = render_skeleton(template, None, "side", Placement(x + 150, y + 120, 80), (800, 1200))
    mask = photo[y : y + h, x : x + w]
    project = Project()
    project.views["side"] = View("side", "/photos/herd.png", axis="side", template="horse")
    project.snapshots["s01"] = Snapshot("s01", "side", mask, BBOX, flipped=flipped)
    project.parameters = replace(Parameters(), seed=1)
    return project, photo


@pytest.fixture(scope="module")
def fitted():
    out = {}
    for flipped in (False, True):
        project, photo = _project(flipped)
        out[flipped] = (project, photo, posing.compute_fit(project, "s01"))
    return out


@pytest.mark.parametrize("flipped", [False, True])
def test_a_fit_is_placed_in_photo_pixels(fitted, flipped):
    project, photo, fit = fitted[flipped]
    assert fit.snapshot_id == "s01" and fit.template == "horse" and not fit.manual
    assert fit.iou > 0.9
    drawn = render_skeleton(
        load_template("horse"), fit.pose, "side", Placement.from_dict(fit.placement), photo.shape
    )
    assert iou(drawn, photo) == pytest.approx(fit.iou, abs=0.02)
    xy = posing.skeleton_xy(project, fit)
    x, y, w, h = BBOX
    assert (xy[:, 0] > x - 20).all() and (xy[:, 0] < x + w + 20).all()
    assert (xy[:, 1] > y - 20).all() and (xy[:, 1] < y + h + 20).all()
    outlines = posing.bone_outlines(project, fit)
    assert "muzzle" in outlines and outlines["muzzle"].shape == (16, 2)


def test_fit_inputs_follow_what_the_fit_depends_on(fitted):
    project, _, fit = fitted[False]
    assert fit.inputs == posing.fit_inputs(project, "s01")
    before = fit.inputs
    project.parameters = replace(project.parameters, fit_method="random")
    assert posing.fit_inputs(project, "s01") != before
    project.parameters = replace(project.parameters, fit_method="default")
    project.views["side"] = replace(project.views["side"], axis=(0.0, 0.1, 1.0))
    assert posing.fit_inputs(project, "s01") != before
    project.views["side"] = replace(project.views["side"], axis="side")
    assert posing.fit_inputs(project, "s01") == before


def test_a_hand_edit_is_manual_locked_and_rescored(fitted):
    project, _, fit = fitted[False]
    bent = (math.cos(0.5), 0.0, 0.0, math.sin(0.5))
    edited = hand_edits.set_joint_rotation(project, fit, "poll", bent)
    assert edited.manual and edited.locked == ("poll",)
    assert edited.pose["poll"] == pytest.approx(bent)
    assert edited.iou < fit.iou
    assert edited.inputs == fit.inputs
    with pytest.raises(TemplateError, match="no joint 'wing'"):
        hand_edits.set_joint_rotation(project, fit, "wing", bent)
    with pytest.raises(FitError):
        hand_edits.set_joint_rotation(project, fit, "poll", (0, 0, 0, 0))


@pytest.mark.parametrize("flipped", [False, True])
def test_dragging_a_joint_points_its_bone_at_the_drop(fitted, flipped):
    project, _, fit = fitted[flipped]
    template = load_template("horse")
    names = template.names
    xy = posing.skeleton_xy(project, fit)
    muzzle, poll = names.index("muzzle"), names.index("poll")
    target = xy[poll] + np.array([60.0, 10.0])
    dragged = hand_edits.drag_joint(project, fit, "muzzle", target)
    assert dragged.locked == ("poll",) and dragged.manual
    after = posing.skeleton_xy(project, dragged)
    direction = after[muzzle] - after[poll]
    wanted = target - after[poll]
    cosine = direction @ wanted / np.linalg.norm(direction) / np.linalg.norm(wanted)
    assert cosine == pytest.approx(1.0, abs=1e-6)
    np.testing.assert_allclose(after[poll], xy[poll], atol=1e-6)
    with pytest.raises(FitError, match="root"):
        hand_edits.drag_joint(project, fit, "pelvis", target)


def test_a_refit_keeps_the_locked_joints(fitted):
    project, _, fit = fitted[False]
    bent = (math.cos(0.3), 0.0, 0.0, math.sin(0.3))
    edited = hand_edits.set_joint_rotation(project, fit, "poll", bent)
    again = posing.refit(project, edited)
    assert again.pose["poll"] == pytest.approx(bent)
    assert again.locked == ("poll",) and again.manual
    assert again.iou >= edited.iou - 0.005  # the fit scores on its working canvas


def test_custom_templates_are_read_relative_to_the_project(tmp_path):
    project, _ = _project(False)
    folder = tmp_path / "gallop.herd"
    (folder / "templates").mkdir(parents=True)
    document = template_to_json(load_template("quadruped"))
    (folder / "templates" / "dog.json").write_text(json.dumps(document))
    project.folder = folder
    project.views["side"] = replace(project.views["side"], template="templates/dog.json")
    assert posing.view_template(project, "side").name == "quadruped"
    project.views["side"] = replace(project.views["side"], template="zebra")
    with pytest.raises(TemplateError, match="neither a built-in template"):
        posing.view_template(project, "side")
    with pytest.raises(FitError, match="no snapshot 'nope'"):
        posing.compute_fit(project, "nope")

"""BVH export: hierarchy, frame count, bvhio round trip, one view and two linked views; Blender."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

with warnings.catch_warnings():  # bvhio 1.5 imports PyGLM as "glm", which PyGLM deprecates
    warnings.simplefilter("ignore", PendingDeprecationWarning)
    import bvhio

from factories.blender import blender_or_skip, blender_reads
from factories.link_synth import render_view, true_pose

from herdstudio.core.errors import ExportError, LinkError
from herdstudio.core.export.bvh import (
    bvh_notes,
    bvh_text,
    euler_zxy,
    project_bvh,
    project_motion,
    root_path,
)
from herdstudio.core.export.folder import export_project
from herdstudio.core.pipeline import is_current
from herdstudio.core.pose import link_step
from herdstudio.core.pose.compose import compose_rotations, linked_motion, view_motion
from herdstudio.core.pose.fitting import angles_pose
from herdstudio.core.pose.quaternions import quat_about
from herdstudio.core.pose.template_json import load_template
from herdstudio.core.project.model import Cycle, Fit, Project, Snapshot, View

TEMPLATE = load_template("goose")


def _view_angles(axis: str, phase: float) -> dict[str, float]:
    """In-plane angles of a wing beat as ``axis`` shows it (side: about z, top: about y)."""
    u = 2 * math.pi * phase
    sign = -1.0 if axis == "side" else 1.0
    return {
        "pelvis": 5 * math.sin(u),
        "shoulder_r": sign * 20 * math.sin(u),
        "wrist_r": sign * 25 * math.sin(u - 1.2),
        "neck_1": 10 * math.cos(u),
    }


def _project(views: dict[str, int]) -> Project:
    """Views (axis -> cycle length) of goose cut-outs with hand-made in-plane fits."""
    project = Project()
    for axis, length in views.items():
        project.views[axis] = View(axis, f"/nowhere/{axis}.png", axis=axis, template="goose")
        order = []
        for k in range(length):
            sid = f"{axis}{k:02d}"
            mask = render_view(TEMPLATE, true_pose(k / length), axis)
            bbox = (100 * k, 40, mask.shape[1], mask.shape[0])
            project.snapshots[sid] = Snapshot(sid, axis, mask, bbox)
            pose = angles_pose(TEMPLATE, _view_angles(axis, k / length), axis)
            ty = 40 + mask.shape[0] * (0.55 + 0.05 * math.sin(2 * math.pi * k / length))
            placement = {"tx": 100 * k + mask.shape[1] / 2, "ty": ty, "scale": 220.0, "flip": 0.0}
            project.fits[sid] = Fit(sid, "goose", pose, placement, 0.9, "in")
            order.append(sid)
        project.cycles[axis] = Cycle(
            axis, tuple(order), "full", 0.0, {}, (), (order[0], order[-1]), "test"
        )
    return project


def _read(text: str, tmp_path: Path):
    path = tmp_path / "motion.bvh"
    path.write_text(text)
    return bvhio.readAsBvh(str(path))


def _joints(root) -> list:
    return [joint for joint, _, _ in root.layout()]


def _check_round_trip(bvh, motion, translations):
    by_name = {joint.Name: joint for joint in _joints(bvh.Root)}
    assert list(by_name) == sorted(by_name, key=TEMPLATE.names.index)  # parents first
    assert set(by_name) == set(TEMPLATE.names)
    assert bvh.FrameCount == motion.frames
    for j, name in enumerate(TEMPLATE.names):
        joint = by_name[name]
        assert len(joint.Keyframes) == motion.frames
        np.testing.assert_allclose(joint.Offset, TEMPLATE.offsets[j] if j else 0.0, atol=1e-6)
        for f, key in enumerate(joint.Keyframes):
            q = np.array([key.Rotation.w, key.Rotation.x, key.Rotation.y, key.Rotation.z])
            assert abs(float(np.dot(q, motion.rotations[f, j]))) == pytest.approx(1.0, abs=1e-4)
            expected = motion.rotations[f, j] * np.sign(np.dot(q, motion.rotations[f, j]))
            np.testing.assert_allclose(q, expected, atol=1e-4)
    positions = np.array([list(k.Position) for k in by_name[TEMPLATE.root].Keyframes])
    np.testing.assert_allclose(positions, translations, atol=1e-4)


def test_euler_zxy_is_rz_rx_ry():
    q = compose_rotations(
        quat_about(np.array([0.0, 0.0, 1.0]), 0.3),
        compose_rotations(
            quat_about(np.array([1.0, 0.0, 0.0]), -0.2), quat_about(np.array([0, 1.0, 0]), 0.5)
        ),
    )
    np.testing.assert_allclose(euler_zxy(q), np.degrees([0.3, -0.2, 0.5]), atol=1e-9)


def test_one_view_bvh_holds_the_planar_motion(tmp_path):
    project = _project({"side": 8})
    text, notes = project_bvh(project, link_current=is_current(project, "link"))
    assert "planar motion of side, 8 frames" in notes[-1]
    assert text.startswith("HIERARCHY\nROOT pelvis\n")
    assert "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation" in text
    assert text.count("CHANNELS 3 Zrotation Xrotation Yrotation") == len(TEMPLATE.names) - 1
    assert "Frame Time: 0.08333333" in text  # the project's 12 fps
    motion = view_motion(project, "side")
    translations = root_path(project, motion)
    assert translations[:, 2] == pytest.approx(0.0) and np.ptp(translations[:, 1]) > 0.01
    _check_round_trip(_read(text, tmp_path), motion, translations)


def test_two_linked_views_give_the_composed_3d_motion(tmp_path):
    project = _project({"side": 12, "top": 8})
    project.link = link_step.compute_link(project)
    assert project.link.method == "shared" and len(project.link.pairs) == 12
    motion, notes = project_motion(project, link_current=is_current(project, "link"))
    assert motion.views == ("side", "top") and motion.frames == 12
    wing = TEMPLATE.index("shoulder_r")
    axes = [np.abs(motion.rotations[:, wing, 1:]).max(axis=0) > 1e-3]
    assert axes[0][1] and axes[0][2]  # turns about y (top view) and z (side view)
    text, notes = project_bvh(project, link_current=is_current(project, "link"))
    assert "composed 3-D motion of side + top, 12 frames" in notes[-1]
    _check_round_trip(_read(text, tmp_path), motion, root_path(project, motion))


def test_a_stale_link_exports_one_view_and_says_so():
    project = _project({"side": 6, "top": 6})
    project.link = link_step.compute_link(project)
    sid = "top00"
    fit = project.fits[sid]
    project.fits[sid] = Fit(sid, "goose", {}, fit.placement, 0.9, "in")  # a hand edit
    motion, notes = project_motion(project, link_current=is_current(project, "link"))
    assert motion.views == ("side",) and "out of date" in notes[0]
    project.link = None
    with pytest.raises(LinkError, match="no link"):
        linked_motion(project)


def test_export_folder_writes_motion_bvh_and_notes(tmp_path):
    project = _project({"side": 6})
    result = export_project(project, tmp_path / "out", formats="bvh", link_current=False)
    assert result.files == ("motion.bvh",)
    assert any("planar motion of side" in note for note in result.notes)
    bvh = bvhio.readAsBvh(str(tmp_path / "out" / "motion.bvh"))
    assert bvh.FrameCount == 6 and len(_joints(bvh.Root)) == len(TEMPLATE.names)
    with pytest.raises(ExportError, match="do not fit"):
        bvh_text(TEMPLATE, np.tile([1.0, 0, 0, 0], (2, 3, 1)), np.zeros((2, 3)), fps=10)
    empty = Project()
    empty.views["side"] = View("side", "/nowhere.png", axis="side", template="goose")
    result = export_project(project, tmp_path / "again", formats=["bvh", "poses"])
    assert "motion.bvh" in result.files
    assert bvh_notes(empty, link_current=False) == (
        "no motion.bvh: BVH needs a view whose cycle frames all have a fitted skeleton",
    )


BLENDER_KEYS = """
keys = {len(curve.keyframe_points) for curve in arm.animation_data.action.fcurves}
print('HERDSTUDIO ' + json.dumps({'bones': len(arm.data.bones), 'frames': sorted(keys)}))
"""


@pytest.mark.slow
def test_blender_imports_the_bvh_with_every_joint_and_frame(tmp_path):
    blender_or_skip()
    project = _project({"side": 12, "top": 8})
    project.link = link_step.compute_link(project)
    path = tmp_path / "motion.bvh"
    path.write_text(project_bvh(project, link_current=is_current(project, "link"))[0])
    found = blender_reads(path, BLENDER_KEYS, tmp_path)
    assert found == {"bones": len(TEMPLATE.names), "frames": [12]}  # every curve: 12 keys

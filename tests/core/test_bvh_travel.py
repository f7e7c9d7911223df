"""The BVH root walks on: a forward speed from the feet in contact, or the template's size.

A synthetic quadruped walk with a known stride checks ``forward_speed``; the shipped
two-view example's BVH is imported into Blender, where its root must travel forward.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from factories.blender import blender_or_skip, blender_reads

from herdstudio.core.export.bvh import anchor_path, project_bvh, project_motion, root_path
from herdstudio.core.pipeline import is_current
from herdstudio.core.pose.compose_travel import (
    STRIDE_PER_LEG,
    foot_joints,
    forward_speed,
    heading_direction,
    leg_length,
    travel,
)
from herdstudio.core.pose.quaternions import quat_about
from herdstudio.core.pose.template_json import load_template
from herdstudio.core.project.disk.io import load_project

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "mastiff-two-views"
BVH = EXAMPLE / "export" / "motion.bvh"
DOG = load_template("dog")
Z = np.array([0.0, 0.0, 1.0])
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def _walk(template, frames: int, swing: float, duty: float = 0.6) -> np.ndarray:
    """(frames, J, 4) a walk in place: each leg turns about z from +swing to -swing in
    stance (a share ``duty`` of the cycle, at a steady rate) and back in swing, the
    four legs a quarter cycle apart."""
    rotations = np.tile(IDENTITY, (frames, len(template.names), 1))
    legs = {"shoulder_r": 0.0, "hip_l": 0.25, "shoulder_l": 0.5, "hip_r": 0.75}
    for name, offset in legs.items():
        j = template.index(name)
        for f in range(frames):
            phase = (f / frames + offset) % 1.0
            if phase < duty:
                angle = swing * (1 - 2 * phase / duty)
            else:
                angle = -swing + 2 * swing * (phase - duty) / (1 - duty)
            rotations[f, j] = quat_about(Z, angle)
    return rotations


def _stance_speed(template, swing: float, frames: int, duty: float) -> float:
    """What a foot moves backwards per frame in stance (small angles: leg length x rate)."""
    return leg_length(template) * math.sin(swing) * 2 / (duty * frames)


def test_the_feet_of_a_walk_give_its_forward_speed():
    assert [DOG.names[i] for i in foot_joints(DOG)] == [
        "fore_toe_r",
        "fore_toe_l",
        "hind_toe_r",
        "hind_toe_l",
    ]
    rotations = _walk(DOG, 24, math.radians(20))
    speed, source = forward_speed(DOG, rotations)
    assert source == "feet"
    assert speed == pytest.approx(_stance_speed(DOG, math.radians(20), 24, 0.6), rel=0.15)
    path = travel(DOG, rotations)
    assert path[0] == pytest.approx([0, 0, 0]) and path[-1][0] == pytest.approx(23 * speed)
    np.testing.assert_allclose(heading_direction(rotations), [1, 0, 0], atol=1e-9)


def test_a_turned_body_travels_along_its_heading():
    rotations = _walk(DOG, 24, math.radians(20))
    rotations[:, 0] = quat_about(np.array([0.0, 1.0, 0.0]), math.radians(30))
    heading = heading_direction(rotations)
    np.testing.assert_allclose(heading, [math.cos(math.radians(30)), 0, -0.5], atol=1e-9)
    path = travel(DOG, rotations)
    assert np.cross(path[-1], heading) == pytest.approx([0, 0, 0], abs=1e-12)


def test_a_standing_animal_gets_a_stride_of_its_size():
    rotations = np.tile(IDENTITY, (12, len(DOG.names), 1))
    speed, source = forward_speed(DOG, rotations)
    assert source == "template"
    assert speed * 12 == pytest.approx(STRIDE_PER_LEG * leg_length(DOG))


def test_the_example_bvh_root_travels_forward_and_still_bobs():
    project = load_project(EXAMPLE)
    motion, _ = project_motion(project, link_current=is_current(project, "link"))
    path, bob = root_path(project, motion), anchor_path(project, motion)
    assert motion.views == ("front", "rear")
    np.testing.assert_allclose(path - bob, travel(motion.template, motion.rotations))
    stride = (path[-1, 0] - path[0, 0]) * motion.frames / (motion.frames - 1)
    assert 0.3 <= stride / leg_length(motion.template) <= 3.0  # it walks on, by a stride
    assert np.ptp(bob[:, 1]) > 0.005  # and still bobs over its feet


BLENDER_ROOT = """
root = [b for b in arm.pose.bones if b.parent is None][0]
scene = bpy.context.scene
first, last = (int(round(f)) for f in arm.animation_data.action.frame_range)
heads = []
for frame in range(first, last + 1):
    scene.frame_set(frame)
    heads.append(list(arm.matrix_world @ root.head))
print('HERDSTUDIO ' + json.dumps({'bones': len(arm.data.bones), 'heads': heads}))
"""


@pytest.mark.slow
def test_blender_moves_the_example_root_forward_over_the_cycle(tmp_path):
    blender_or_skip()
    project = load_project(EXAMPLE)
    shipped, _ = project_bvh(project, link_current=is_current(project, "link"))
    assert BVH.read_text() == shipped  # the shipped file is what the code exports
    found = blender_reads(BVH, BLENDER_ROOT, tmp_path)
    heads = np.array(found["heads"])
    assert found["bones"] == len(DOG.names) and len(heads) == 12
    forward = heads[:, 0] - heads[0, 0]  # BVH x (the animal's forward) is Blender's x
    motion, _ = project_motion(project, link_current=is_current(project, "link"))
    expected = root_path(project, motion)[:, 0]
    np.testing.assert_allclose(forward, expected - expected[0], atol=1e-3)
    assert forward[-1] > 0.3 * leg_length(DOG)  # more than the bob: it travels

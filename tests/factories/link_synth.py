"""A goose beating its wings in 3-D by a known periodic pose, seen along side, top and front.

The motion (phase u in [0, 1), one wing beat): each shoulder rolls about the body axis x
(the flap, about 30 deg, with a second harmonic: the downstroke is not the upstroke played
backwards), sweeps about the vertical y (20 deg, a quarter beat ahead of the flap, so the
wing tip draws a loop), and the hand sweeps and folds a fifth of a beat behind; the head
nods about z and the tail tilts. Silhouettes are the template's bone ellipses drawn from
the 3-D pose (``render.render_skeleton``); they are then fitted by the real fitter
(``fitting.fit_pose``), so a link sees only what each view's in-plane fit recovered.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from herdstudio.core.pose.fitting import fit_pose
from herdstudio.core.pose.kinematics import Placement, skeleton_2d
from herdstudio.core.pose.linking import ViewCycle
from herdstudio.core.pose.quaternions import quat_about, quat_multiply
from herdstudio.core.pose.render import render_skeleton, skeleton_polygons
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.pose.template_json import load_template

X, Y, Z = np.eye(3)
PIXELS_PER_UNIT = 220.0


def goose() -> Template:
    return load_template("goose")


def true_pose(phase: float) -> dict[str, tuple[float, float, float, float]]:
    """The known 3-D pose (joint -> local quaternion) at ``phase`` of the beat."""
    u = 2 * math.pi * phase
    flap = math.radians(30) * (math.sin(u) + 0.35 * math.sin(2 * u)) / 1.2
    sweep = math.radians(20) * math.cos(u)
    hand = u - 0.4 * math.pi
    hand_sweep, hand_fold = math.radians(25) * math.sin(hand), math.radians(15) * math.sin(hand)
    nod = math.radians(15) * math.sin(u + 1.0)
    tail = math.radians(12) * math.sin(u - 0.5)
    pose = {}
    for side, sign in (("r", 1.0), ("l", -1.0)):  # the left wing mirrors the right one
        shoulder = quat_multiply(quat_about(Y, -sign * sweep), quat_about(X, sign * flap))
        wrist = quat_multiply(quat_about(Y, -sign * hand_sweep), quat_about(X, sign * hand_fold))
        pose[f"shoulder_{side}"] = tuple(shoulder)
        pose[f"wrist_{side}"] = tuple(wrist)
    pose["neck_1"] = tuple(quat_about(Z, nod))
    pose["tail_base"] = tuple(quat_about(Z, tail))
    return pose


def render_view(template: Template, pose, axis: str, margin: int = 12) -> np.ndarray:
    """The bool silhouette of ``pose`` seen along ``axis``, cropped with a margin."""
    uv = skeleton_2d(template, pose, axis)
    polygons, _ = skeleton_polygons(template, uv)
    points = polygons.reshape(-1, 2) * PIXELS_PER_UNIT
    lo, hi = points.min(axis=0), points.max(axis=0)
    width = int(math.ceil(hi[0] - lo[0])) + 2 * margin
    height = int(math.ceil(hi[1] - lo[1])) + 2 * margin
    placement = Placement(margin - lo[0], margin + hi[1], PIXELS_PER_UNIT)
    return render_skeleton(template, pose, axis, placement, (height, width))


@dataclass(frozen=True, eq=False)
class Fitted:
    """The real fitter's results on the silhouettes of one view: per phase, in order."""

    poses: list[dict]
    placements: list[Placement]
    masks: list[np.ndarray]

    def cycle(self, template: Template, axis: str, frames, *, silhouettes: bool = True):
        """A ``ViewCycle`` of the given frame indices (with the silhouettes, or without)."""
        extra = {}
        if silhouettes:
            extra = {
                "masks": [self.masks[k] for k in frames],
                "placements": [self.placements[k] for k in frames],
            }
        return ViewCycle(template, axis, [self.poses[k] for k in frames], **extra)


def fitted_views(template: Template, axis: str, phases, *, budget: int = 5000) -> Fitted:
    """The real fitter's in-plane fits of the silhouettes at ``phases`` along ``axis``."""
    poses, placements, masks = [], [], []
    for phase in phases:
        mask = render_view(template, true_pose(phase), axis)
        result = fit_pose(template, mask, axis=axis, budget=budget, rng=0)
        poses.append(result.pose)
        placements.append(result.placement)
        masks.append(mask)
    return Fitted(poses, placements, masks)

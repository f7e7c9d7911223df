"""The fitted skeleton drawn over a playback sprite, in the sprite canvas's pixels.

``core.sprites`` documents its geometry: when every frame has a fit, the skeleton root
of every frame sits on ``anchor_xy`` and each animal is scaled to the cycle's median fit
scale times ``SpriteSet.scale``; a flipped snapshot is mirrored. So the skeleton's
placement on the canvas follows from those documented values, and the bone outlines
come from the core's kinematics and rendering (``render.skeleton_polygons``).
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QPointF
from PySide6.QtGui import QPolygonF

from herdstudio.core.animate.sprites import SpriteSet
from herdstudio.core.errors import HerdstudioError
from herdstudio.core.pose.kinematics import Placement, skeleton_2d
from herdstudio.core.pose.posing import view_template
from herdstudio.core.pose.render import skeleton_polygons
from herdstudio.core.project.model import Project


def canvas_placement(project: Project, sprites: SpriteSet, snapshot_id: str) -> Placement | None:
    """Where a frame's skeleton lies on its sprite canvas (None without fits)."""
    fit = project.fits.get(snapshot_id)
    if sprites.anchor_source != "fit" or fit is None:
        return None
    scales = [
        float(project.fits[s].placement["scale"]) for s in sprites.snapshot_ids if s in project.fits
    ]
    snapshot = project.snapshots.get(snapshot_id)
    flip = bool(fit.placement.get("flip", 0.0)) ^ bool(snapshot is not None and snapshot.flipped)
    x, y = sprites.anchor_xy
    return Placement(x, y, sprites.scale * float(np.median(scales)), flip)


def skeleton_outline(
    project: Project, sprites: SpriteSet, snapshot_id: str
) -> tuple[list[QPolygonF], list[QPointF]]:
    """Bone ellipses and joints of a frame's fitted skeleton on its sprite canvas."""
    placement = canvas_placement(project, sprites, snapshot_id)
    if placement is None:
        return [], []
    fit = project.fits[snapshot_id]
    view = project.views[sprites.view]
    try:
        template = view_template(project, sprites.view)
        uv = skeleton_2d(template, fit.pose, view.axis)
    except HerdstudioError:
        return [], []
    polygons, _ = skeleton_polygons(template, uv)
    outlines = [
        QPolygonF([QPointF(float(x), float(y)) for x, y in placement.apply(poly)])
        for poly in polygons
    ]
    joints = [QPointF(float(x), float(y)) for x, y in placement.apply(uv)]
    return outlines, joints

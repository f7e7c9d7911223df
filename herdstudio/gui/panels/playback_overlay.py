"""The fitted skeleton drawn over a playback sprite, in the sprite canvas's pixels.

Each sprite carries its photo-to-canvas transform (``core.sprites``:
``Sprite.transform``, ``canvas_placement``), so the skeleton's placement on the canvas
follows from the fit's placement in the photo, and the bone outlines
come from the core's kinematics and rendering (``render.skeleton_polygons``).
"""

from __future__ import annotations

from PySide6.QtCore import QPointF
from PySide6.QtGui import QPolygonF

from herdstudio.core.animate.sprite_set import SpriteSet
from herdstudio.core.animate.sprite_set import canvas_placement as sprite_canvas_placement
from herdstudio.core.errors import HerdstudioError
from herdstudio.core.pose.kinematics import Placement, skeleton_2d
from herdstudio.core.pose.posing import view_template
from herdstudio.core.pose.render import skeleton_polygons
from herdstudio.core.project.model import Project


def canvas_placement(project: Project, sprites: SpriteSet, snapshot_id: str) -> Placement | None:
    """Where a frame's skeleton lies on its sprite canvas (None without a fit)."""
    fit = project.fits.get(snapshot_id)
    frame = next((s for s in sprites.sprites if s.snapshot_id == snapshot_id), None)
    if fit is None or frame is None or sprites.anchor_source == "ground":
        return None
    placed = sprite_canvas_placement(frame, fit)
    return None if placed is None else Placement(*placed)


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

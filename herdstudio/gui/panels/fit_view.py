"""One snapshot with its fitted skeleton: bone ellipses over the cut-out, bones to drag.

The canvas shows a crop of the photo around the snapshot (scene = crop pixels) with the
mask tinted and the skeleton drawn from the core: joint positions from
``planar.PlanarChain``, outlines from ``render.skeleton_polygons``. Dragging a bone
turns the joint it hangs from about its parent in the picture plane (within the joint's
limits); the view previews it live and emits the new pose on release, one undo step.
"""

from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import QObject, QPointF, Signal
from PySide6.QtGui import QBrush, QColor, QMouseEvent, QPen, QPolygonF
from PySide6.QtWidgets import (
    QGraphicsEllipseItem,
    QGraphicsItem,
    QGraphicsLineItem,
    QGraphicsPolygonItem,
    QWidget,
)

from herdstudio.core.pose.kinematics import Placement, Pose
from herdstudio.core.pose.planar import PlanarChain
from herdstudio.core.pose.render import skeleton_polygons
from herdstudio.core.pose.skeleton import Template
from herdstudio.gui.canvas import ImageCanvas, cosmetic_pen
from herdstudio.gui.imaging import mask_overlay

MARGIN = 0.25
"""Crop margin around the snapshot, as a share of its larger side."""
PICK_PX = 14.0
"""How close (screen pixels) a press must be to a bone to grab it."""
BONE = QColor(255, 196, 64)
BONE_FILL = QColor(255, 196, 64, 38)
LOCKED = QColor(235, 80, 80)
JOINT = QColor(250, 250, 250)
ACTIVE = QColor(90, 200, 255)


class FitCanvas(ImageCanvas):
    """The crop of the photo, the mask, and the skeleton; bones can be dragged."""

    pose_dragged = Signal(str, object)
    """The joint that was turned and the new pose (joint -> quaternion), on release."""
    pose_previewed = Signal(str, object)
    """The joint being turned and the pose during a drag (for a live IoU)."""
    drag_cancelled = Signal()
    """A bone drag released where it started: nothing changed."""
    joint_clicked = Signal(str)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.origin = (0, 0)
        self.template: Template | None = None
        self.axis: object = "side"
        self.pose: Pose | None = None
        self.placement: Placement | None = None
        self.locked: frozenset[str] = frozenset()
        self.selected: str | None = None
        self._items: list[QGraphicsItem] = []
        self.joint_points = np.zeros((0, 2))
        self.tool = BoneDragTool(self)

    def show_crop(self, crop: np.ndarray | None, mask_layer: np.ndarray | None, at: tuple) -> None:
        """Show the photo crop (its top-left at photo ``origin``) and the mask tint at ``at``."""
        self.set_image(crop)
        self.set_layer("mask", mask_layer, at, z=1)

    def show_skeleton(
        self,
        template: Template | None,
        axis: object,
        pose: Pose | None,
        placement: Placement | None,
        locked: frozenset[str] = frozenset(),
    ) -> None:
        """Draw the skeleton; ``placement`` is in photo pixels."""
        self.template, self.axis, self.pose = template, axis, pose
        self.placement, self.locked = placement, locked
        self._redraw(pose)

    def crop_placement(self) -> Placement | None:
        """The placement in crop (scene) pixels."""
        if self.placement is None:
            return None
        p = self.placement
        return Placement(p.tx - self.origin[0], p.ty - self.origin[1], p.scale, p.flip)

    def _redraw(self, pose: Pose | None) -> None:
        for item in self._items:
            self.scene().removeItem(item)
        self._items = []
        placement = self.crop_placement()
        if self.template is None or placement is None:
            self.joint_points = np.zeros((0, 2))
            return
        chain = PlanarChain(self.template, self.axis, pose)
        uv = chain.positions(np.zeros(len(self.template.names)))
        self.joint_points = placement.apply(uv)
        polygons, _ = skeleton_polygons(self.template, uv)
        for polygon in polygons:
            points = QPolygonF([QPointF(float(x), float(y)) for x, y in placement.apply(polygon)])
            item = QGraphicsPolygonItem(points)
            item.setPen(cosmetic_pen(BONE, 1.4))
            item.setBrush(QBrush(BONE_FILL))
            self._add(item, 5)
        for j, parent in enumerate(self.template.parents):
            if parent >= 0:
                (x0, y0), (x1, y1) = self.joint_points[parent], self.joint_points[j]
                line = QGraphicsLineItem(x0, y0, x1, y1)
                line.setPen(cosmetic_pen(BONE.darker(130), 2.0))
                self._add(line, 6)
        for name, (x, y) in zip(self.template.names, self.joint_points, strict=True):
            self._add(self._joint_dot(name, x, y), 7)

    def _joint_dot(self, name: str, x: float, y: float) -> QGraphicsEllipseItem:
        locked = name in self.locked
        radius = 5.0 if locked or name == self.selected else 3.5
        dot = QGraphicsEllipseItem(-radius, -radius, 2 * radius, 2 * radius)
        dot.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations)
        dot.setPos(float(x), float(y))
        dot.setBrush(LOCKED if locked else ACTIVE if name == self.selected else JOINT)
        dot.setPen(QPen(QColor(20, 20, 20), 1.0))
        dot.setToolTip(f"{name} (locked)" if locked else name)
        return dot

    def _add(self, item: QGraphicsItem, z: float) -> None:
        self.add_item(item, z)
        self._items.append(item)

    def preview(self, pose: Pose) -> None:
        """Draw a pose during a drag without changing the committed one."""
        self._redraw(pose)

    def joint_view_pos(self, name: str) -> QPointF:
        """A joint's position in viewport pixels (for tests)."""
        x, y = self.joint_points[self.template.index(name)]
        return QPointF(self.mapFromScene(QPointF(float(x), float(y))))


STILL = math.radians(0.25)
"""A drag released within this angle of where it started turns nothing (records no step)."""


class BoneDragTool(QObject):
    """Press on a bone, drag to turn it about the joint it hangs from."""

    def __init__(self, canvas: FitCanvas) -> None:
        super().__init__(canvas)
        self.canvas = canvas
        self._drag: tuple[int, PlanarChain, float, np.ndarray] | None = None
        self._pose: Pose | None = None

    def press(self, pos: QPointF, event: QMouseEvent) -> None:
        canvas = self.canvas
        if canvas.template is None or canvas.placement is None or not len(canvas.joint_points):
            return
        hit = self._pick(pos)
        if hit is None:
            return
        _bone_end, pivot = hit
        if pivot is None:
            return
        canvas.joint_clicked.emit(canvas.template.names[pivot])
        chain = PlanarChain(canvas.template, canvas.axis, canvas.pose)
        centre = canvas.joint_points[pivot]
        start = math.atan2(pos.y() - centre[1], pos.x() - centre[0])
        self._drag = (pivot, chain, start, centre)
        self._pose = None

    def move(self, pos: QPointF, event: QMouseEvent) -> None:
        if self._drag is None:
            return
        pivot, chain, start, centre = self._drag
        image_delta = math.atan2(pos.y() - centre[1], pos.x() - centre[0]) - start
        image_delta = math.remainder(image_delta, 2 * math.pi)
        model_delta = image_delta if self.canvas.placement.flip else -image_delta
        theta = np.zeros(len(chain.template.names))
        theta[pivot] = float(np.clip(model_delta, chain.lo[pivot], chain.hi[pivot]))
        self._pose = chain.pose(theta) if abs(theta[pivot]) > STILL else None
        self.canvas.preview(self._pose if self._pose is not None else self.canvas.pose)
        if self._pose is not None:
            self.canvas.pose_previewed.emit(chain.template.names[pivot], self._pose)

    def release(self, pos: QPointF, event: QMouseEvent) -> None:
        drag, pose = self._drag, self._pose
        self._drag, self._pose = None, None
        if drag is not None and pose is not None:
            self.canvas.pose_dragged.emit(self.canvas.template.names[drag[0]], pose)
        elif drag is not None:
            self.canvas.drag_cancelled.emit()

    def cursor_radius(self) -> float:
        return 0.0

    def _pick(self, pos: QPointF) -> tuple[int, int | None] | None:
        """The nearest bone's end joint under ``pos`` and the joint that turns it."""
        canvas = self.canvas
        template, points = canvas.template, canvas.joint_points
        p = np.array([pos.x(), pos.y()])
        tolerance = PICK_PX / max(canvas.zoom(), 1e-6)
        best, best_distance = None, tolerance
        for j, parent in enumerate(template.parents):
            if parent < 0:
                continue
            distance = _segment_distance(p, points[parent], points[j])
            if distance < best_distance:
                best, best_distance = j, distance
        if best is None:
            return None
        return best, self._turning_joint(int(template.parents[best]))

    def _turning_joint(self, joint: int) -> int | None:
        """The joint that turns a bone: its parent, or the first ancestor free to turn.

        Locks only keep a joint out of a refit; a hand drag may still turn it.
        """
        template, canvas = self.canvas.template, self.canvas
        chain = PlanarChain(template, canvas.axis, canvas.pose)
        while joint >= 0:
            if chain.hi[joint] > chain.lo[joint]:
                return joint
            joint = int(template.parents[joint])
        return None


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = float(np.clip(np.dot(p - a, ab) / max(float(np.dot(ab, ab)), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


def crop_box(bbox: tuple[int, int, int, int], photo_shape: tuple[int, ...]) -> tuple[int, ...]:
    """The crop (x0, y0, x1, y1) shown around a snapshot, inside the photo."""
    x, y, w, h = bbox
    pad = int(MARGIN * max(w, h))
    height, width = photo_shape[:2]
    return max(0, x - pad), max(0, y - pad), min(width, x + w + pad), min(height, y + h + pad)


def mask_tint(mask: np.ndarray) -> np.ndarray:
    """The snapshot's mask as a light tint with an outline."""
    return mask_overlay(mask, QColor(80, 220, 140), alpha=50)

"""The template drawn at rest along a view axis, with joints the user drags.

Scene units are template units times ``SCALE`` (x right, y down, the root at 0, 0).
A drag moves the joint in the picture plane (its depth along the view axis is kept);
the canvas previews it live and reports the new rest offset on release, so one drag is
one undo step. Bone outlines come from the core (``render.skeleton_polygons``).
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QPointF, Qt, Signal
from PySide6.QtGui import (
    QBrush,
    QColor,
    QMouseEvent,
    QPainter,
    QPen,
    QPolygonF,
    QResizeEvent,
    QWheelEvent,
)
from PySide6.QtWidgets import (
    QGraphicsEllipseItem,
    QGraphicsItem,
    QGraphicsScene,
    QGraphicsView,
    QWidget,
)

from herdstudio.core.errors import TemplateError
from herdstudio.core.pose.kinematics import forward_kinematics, view_basis
from herdstudio.core.pose.render import skeleton_polygons
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.project.model import ViewAxis
from herdstudio.gui.panels.template_edits import set_offset

SCALE = 100.0
BONE_FILL = QColor(90, 170, 255, 60)
BONE_LINE = QColor(120, 190, 255)
HANDLE = QColor(240, 240, 240)
SELECTED = QColor(255, 180, 40)
MIRRORED = QColor(200, 120, 255)
HANDLE_RADIUS = 6.0


class TemplateCanvas(QGraphicsView):
    """Draws a template at rest; joints are draggable handles."""

    joint_selected = Signal(str)
    joint_moved = Signal(str, tuple)
    """A joint's name and its new rest offset (x, y, z), after a drag."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setScene(QGraphicsScene(self))
        self.setRenderHint(QPainter.RenderHint.Antialiasing)
        self.setBackgroundBrush(QBrush(QColor(38, 40, 44)))
        self.setTransformationAnchor(QGraphicsView.ViewportAnchor.AnchorUnderMouse)
        self.template: Template | None = None
        self.axis: ViewAxis = "side"
        self.selected: str | None = None
        self.handles: dict[str, QGraphicsEllipseItem] = {}
        self._drag: tuple[str, QPointF, tuple[float, float, float]] | None = None
        self._preview: Template | None = None
        self._zoomed_by_user = False

    def show_template(self, template: Template | None, axis: ViewAxis | None = None) -> None:
        """Draw ``template`` (along ``axis`` if given) and frame it."""
        self.template = template
        if axis is not None:
            self.axis = axis
        self._draw(template)
        self._zoomed_by_user = False
        self.fit()

    def select(self, name: str | None) -> None:
        """Highlight one joint."""
        self.selected = name
        self._draw(self._preview or self.template)

    def fit(self) -> None:
        """Show the whole skeleton."""
        rect = self.scene().itemsBoundingRect()
        if not rect.isEmpty():
            self.fitInView(rect.adjusted(-30, -30, 30, 30), Qt.AspectRatioMode.KeepAspectRatio)

    def handle_view_pos(self, name: str) -> QPointF:
        """Where a joint's handle is, in viewport pixels (for tests and tooltips)."""
        return QPointF(self.mapFromScene(self.handles[name].pos()))

    # -- drawing --------------------------------------------------------------------------

    def scene_points(self, template: Template) -> np.ndarray:
        """(J, 2) scene positions of the joints at rest."""
        uv = view_basis(self.axis).project(forward_kinematics(template))
        return np.stack([uv[:, 0] * SCALE, -uv[:, 1] * SCALE], axis=1)

    def _draw(self, template: Template | None) -> None:
        scene = self.scene()
        scene.clear()
        self.handles = {}
        if template is None:
            return
        points = self.scene_points(template)
        uv = np.stack([points[:, 0], -points[:, 1]], axis=1) / SCALE
        polygons, _ = skeleton_polygons(template, uv)
        for polygon in polygons:
            item = scene.addPolygon(
                QPolygonF([QPointF(x * SCALE, -y * SCALE) for x, y in polygon]),
                _pen(BONE_LINE, 1.0),
                QBrush(BONE_FILL),
            )
            item.setZValue(0)
        for i, parent in enumerate(template.parents):
            if parent >= 0:
                (x0, y0), (x1, y1) = points[parent], points[i]
                scene.addLine(x0, y0, x1, y1, _pen(BONE_LINE, 2.0)).setZValue(1)
        mirror = self._mirror_of(template, self.selected)
        for name, (x, y) in zip(template.names, points, strict=True):
            color = SELECTED if name == self.selected else MIRRORED if name == mirror else HANDLE
            handle = QGraphicsEllipseItem(
                -HANDLE_RADIUS, -HANDLE_RADIUS, 2 * HANDLE_RADIUS, 2 * HANDLE_RADIUS
            )
            handle.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations)
            handle.setBrush(color)
            handle.setPen(_pen(QColor(20, 20, 20), 1.0))
            handle.setPos(float(x), float(y))
            handle.setZValue(3 if name == self.selected else 2)
            handle.setToolTip(name)
            handle.setData(0, name)
            scene.addItem(handle)
            self.handles[name] = handle

    @staticmethod
    def _mirror_of(template: Template, name: str | None) -> str | None:
        if name is None or name not in template.names:
            return None
        return template.joints[template.index(name)].mirror

    # -- interaction ----------------------------------------------------------------------

    def _joint_at(self, pos: QPointF) -> str | None:
        for item in self.items(pos.toPoint()):
            name = item.data(0)
            if isinstance(name, str) and name in self.handles:
                return name
        return None

    def mousePressEvent(self, event: QMouseEvent) -> None:
        name = self._joint_at(event.position())
        if event.button() != Qt.MouseButton.LeftButton or name is None or self.template is None:
            super().mousePressEvent(event)
            return
        self.selected = name
        self.joint_selected.emit(name)
        joint = self.template.joints[self.template.index(name)]
        self._drag = (name, self.mapToScene(event.position().toPoint()), joint.offset)
        self._draw(self.template)
        event.accept()

    def mouseMoveEvent(self, event: QMouseEvent) -> None:
        if self._drag is None or self.template is None:
            super().mouseMoveEvent(event)
            return
        name, start, offset = self._drag
        if self.template.joints[self.template.index(name)].parent is None:
            return
        delta = self.mapToScene(event.position().toPoint()) - start
        new = self._moved_offset(offset, delta)
        try:
            self._preview = set_offset(self.template, name, new)
        except TemplateError:
            return
        self._draw(self._preview)
        event.accept()

    def mouseReleaseEvent(self, event: QMouseEvent) -> None:
        drag, preview = self._drag, self._preview
        self._drag, self._preview = None, None
        if drag is None:
            super().mouseReleaseEvent(event)
            return
        if preview is not None:
            name = drag[0]
            self.joint_moved.emit(name, preview.joints[preview.index(name)].offset)
        else:
            self._draw(self.template)
        event.accept()

    def wheelEvent(self, event: QWheelEvent) -> None:
        factor = 1.2 ** (event.angleDelta().y() / 120.0)
        self.scale(factor, factor)
        self._zoomed_by_user = True
        event.accept()

    def resizeEvent(self, event: QResizeEvent) -> None:
        super().resizeEvent(event)
        if not self._zoomed_by_user:
            self.fit()

    def _moved_offset(self, offset: tuple[float, float, float], delta: QPointF) -> tuple:
        """The rest offset after moving the joint by ``delta`` scene units in the picture plane."""
        basis = view_basis(self.axis)
        move = (delta.x() / SCALE) * basis.right - (delta.y() / SCALE) * basis.up
        return tuple(float(c) for c in np.asarray(offset) + move)


def _pen(color: QColor, width: float) -> QPen:
    pen = QPen(color, width)
    pen.setCosmetic(True)
    return pen

"""The template drawn at rest along one view axis (an orthographic view), joints draggable.

Scene units are template units times ``SCALE`` (x right, y down, the root at 0, 0).
The editor shows three of these side by side (side, top, front), so every offset can be
set by dragging. As in Blender's armature edit mode and Spine's bone tools:

- drag a joint: move it in this view's plane (its depth is kept; its subtree follows);
- Ctrl+drag a joint: move it alone (its children stay where they are);
- Shift+drag from a joint, or drag on empty canvas: a new child bone of that (or the
  selected) joint, ending where the mouse is released;
- joints on top of each other (left and right in the side view): the selected one is
  picked first, else the one nearest the root; clicking again cycles through them.

The canvas previews live and reports on release, so one drag is one undo step. Edits
never re-frame the view (the scene rect is fixed): a dropped joint stays under the
cursor. Bone outlines come from the core (``render.skeleton_polygons``).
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
from herdstudio.core.pose.kinematics import forward_kinematics
from herdstudio.core.pose.render import skeleton_polygons
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.pose.view_axes import view_basis
from herdstudio.core.project.model import ViewAxis
from herdstudio.gui.panels.template_edits import set_offset

SCALE = 100.0
BONE_FILL = QColor(90, 170, 255, 60)
BONE_LINE = QColor(120, 190, 255)
HANDLE = QColor(240, 240, 240)
SELECTED = QColor(255, 180, 40)
MIRRORED = QColor(200, 120, 255)
HANDLE_RADIUS = 6.0
FAR_HANDLE = QColor(130, 134, 140)
FAR_DEPTH = 0.01
"""Joints this far behind the picture plane (template units) are drawn small and grey."""


SCENE_HALF = 1e5
"""Half the fixed scene size: big enough for any template, so edits never scroll the view."""


class TemplateCanvas(QGraphicsView):
    """Draws a template at rest along ``axis``; joints are draggable handles."""

    joint_selected = Signal(str)
    joint_moved = Signal(str, tuple)
    """A joint's name and its new rest offset (x, y, z), after a drag."""
    joint_moved_alone = Signal(str, tuple)
    """The same after a Ctrl+drag: the joint moves, its children stay in place."""
    child_requested = Signal(str, tuple)
    """A parent joint's name and the rest offset of a new child drawn from it."""

    def __init__(self, parent: QWidget | None = None, *, axis: ViewAxis = "side") -> None:
        super().__init__(parent)
        self.setScene(QGraphicsScene(self))
        self.scene().setSceneRect(-SCENE_HALF, -SCENE_HALF, 2 * SCENE_HALF, 2 * SCENE_HALF)
        self.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.setVerticalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.setRenderHint(QPainter.RenderHint.Antialiasing)
        self.setBackgroundBrush(QBrush(QColor(38, 40, 44)))
        self.setTransformationAnchor(QGraphicsView.ViewportAnchor.AnchorUnderMouse)
        self.template: Template | None = None
        self.axis: ViewAxis = axis
        self.selected: str | None = None
        self.handles: dict[str, QGraphicsEllipseItem] = {}
        self._drag: tuple[str, QPointF, tuple[float, float, float], str] | None = None
        self._preview: Template | None = None
        self._new_bone: tuple[str, QPointF] | None = None
        self._moved = False
        self._cycle: list[str] = []
        self._zoomed_by_user = False

    def show_template(
        self, template: Template | None, axis: ViewAxis | None = None, *, reframe: bool = True
    ) -> None:
        """Draw ``template`` (along ``axis`` if given); frame it only when ``reframe``."""
        self.template = template
        if axis is not None:
            self.axis = axis
        self._draw(template)
        if reframe:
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
        depth = forward_kinematics(template) @ view_basis(self.axis).axis  # + toward us
        far = depth < -FAR_DEPTH
        for name, (x, y), behind in zip(template.names, points, far, strict=True):
            color = SELECTED if name == self.selected else MIRRORED if name == mirror else HANDLE
            if behind and name not in (self.selected, mirror):
                color = FAR_HANDLE
            radius = HANDLE_RADIUS * (0.7 if behind else 1.0)
            handle = QGraphicsEllipseItem(-radius, -radius, 2 * radius, 2 * radius)
            handle.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations)
            handle.setBrush(color)
            handle.setPen(_pen(QColor(20, 20, 20), 1.0))
            handle.setPos(float(x), float(y))
            handle.setZValue(4 if name == self.selected else 2 if behind else 3)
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

    def joints_at(self, pos: QPointF) -> list[str]:
        """The joints whose handles are under a viewport position, in picking order.

        The selected joint first, then by depth in the tree (the root first), so that in
        the side view a press on the pelvis gets the pelvis, not a hip drawn over it.
        """
        hits = {
            item.data(0)
            for item in self.items(QPointF(pos).toPoint())
            if isinstance(item.data(0), str) and item.data(0) in self.handles
        }
        if self.template is None:
            return []
        order = {name: k for k, name in enumerate(self.template.names)}
        return sorted(hits, key=lambda n: (n != self.selected, _depth(self.template, n), order[n]))

    def mousePressEvent(self, event: QMouseEvent) -> None:
        if event.button() != Qt.MouseButton.LeftButton or self.template is None:
            super().mousePressEvent(event)
            return
        hits = self.joints_at(event.position())
        mods = event.modifiers()
        at = self.mapToScene(event.position().toPoint())
        self._moved = False
        if not hits or mods & Qt.KeyboardModifier.ShiftModifier:
            parent = hits[0] if hits else self.selected
            if parent is None:
                super().mousePressEvent(event)
                return
            self._new_bone = (parent, self.handles[parent].pos())
            event.accept()
            return
        name = hits[0]
        alone = "alone" if mods & Qt.KeyboardModifier.ControlModifier else "subtree"
        # a click (no drag) on an already selected joint of a stack selects the next one
        base = sorted(hits, key=lambda n: (_depth(self.template, n), self.template.index(n)))
        self._cycle = base if name == self.selected else []
        self.selected = name
        self.joint_selected.emit(name)
        joint = self.template.joints[self.template.index(name)]
        self._drag = (name, at, joint.offset, alone)
        self._draw(self.template)
        event.accept()

    def mouseMoveEvent(self, event: QMouseEvent) -> None:
        at = self.mapToScene(event.position().toPoint())
        if self._new_bone is not None:
            self._moved = True
            self._draw(self.template)
            start = self._new_bone[1]
            self.scene().addLine(start.x(), start.y(), at.x(), at.y(), _pen(SELECTED, 2.0))
            event.accept()
            return
        if self._drag is None or self.template is None:
            super().mouseMoveEvent(event)
            return
        name, start, offset, alone = self._drag
        self._moved = True
        if self.template.joints[self.template.index(name)].parent is None:
            return
        new = self._moved_offset(offset, at - start)
        try:
            self._preview = set_offset(self.template, name, new, keep_children=alone == "alone")
        except TemplateError:
            return
        self._draw(self._preview)
        event.accept()

    def mouseReleaseEvent(self, event: QMouseEvent) -> None:
        drag, preview, bone = self._drag, self._preview, self._new_bone
        self._drag, self._preview, self._new_bone = None, None, None
        if bone is not None:
            self._draw(self.template)
            end = self.mapToScene(event.position().toPoint())
            offset = self._moved_offset((0.0, 0.0, 0.0), end - bone[1])
            if self._moved and sum(c * c for c in offset) > 1e-6:
                self.child_requested.emit(bone[0], offset)
            event.accept()
            return
        if drag is None:
            super().mouseReleaseEvent(event)
            return
        name = drag[0]
        if preview is not None:
            signal = self.joint_moved_alone if drag[3] == "alone" else self.joint_moved
            signal.emit(name, preview.joints[preview.index(name)].offset)
        else:
            stack = self._cycle
            if not self._moved and len(stack) > 1:
                following = stack[(stack.index(name) + 1) % len(stack)]
                self.selected = following
                self.joint_selected.emit(following)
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


def _depth(template: Template, name: str) -> int:
    """How many bones lie between a joint and the root."""
    depth, parent = 0, template.parents[template.index(name)]
    while parent >= 0:
        depth, parent = depth + 1, template.parents[parent]
    return depth


def _pen(color: QColor, width: float) -> QPen:
    pen = QPen(color, width)
    pen.setCosmetic(True)
    return pen

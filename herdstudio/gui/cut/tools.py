"""The cut panel's canvas tools: rectangle, strokes (GrabCut labels, brush, eraser), polygon.

Each tool turns mouse input on the ``ImageCanvas`` into one finished gesture — a rectangle,
a stroke's points, a polygon's vertices — shown transiently while it is drawn and emitted
on release. The panel turns each gesture into one undoable edit; tools never touch the
session or the draft.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from PySide6.QtCore import QObject, QPointF, QRectF, Qt, Signal
from PySide6.QtGui import QColor, QMouseEvent, QPainterPath, QPen
from PySide6.QtWidgets import QGraphicsPathItem, QGraphicsRectItem

from herdstudio.gui.canvas import ImageCanvas, cosmetic_pen

CLOSE_DISTANCE_PX = 10.0
"""Clicking this close (screen pixels) to a polygon's first vertex closes it."""
LASSO_MIN_STEP_PX = 2.0


@dataclass(frozen=True)
class StrokeKind:
    """What a stroke tool paints: a GrabCut label, or a direct brush/eraser edit."""

    name: str
    label: str
    title: str
    color: QColor
    refines: bool
    """True: a GrabCut hint that re-runs the cut; False: paints the mask directly."""


STROKE_KINDS = {
    "bg": StrokeKind("bg", "bg", "Sure background", QColor(235, 70, 70), True),
    "fg": StrokeKind("fg", "fg", "Sure foreground", QColor(60, 220, 110), True),
    "probable_bg": StrokeKind(
        "probable_bg", "probable_bg", "Probable background", QColor(245, 160, 60), True
    ),
    "probable_fg": StrokeKind(
        "probable_fg", "probable_fg", "Probable foreground", QColor(120, 230, 220), True
    ),
    "brush": StrokeKind("brush", "fg", "Brush", QColor(90, 170, 255), False),
    "eraser": StrokeKind("eraser", "bg", "Eraser", QColor(255, 255, 255), False),
}
LABEL_KEYS = {"0": "bg", "1": "fg", "2": "probable_bg", "3": "probable_fg"}
"""Keys 0-3 as in OpenCV's grabcut sample."""


def _clamp_rect(a: QPointF, b: QPointF, width: int, height: int) -> tuple[int, int, int, int]:
    x0 = int(np.clip(np.floor(min(a.x(), b.x())), 0, width))
    y0 = int(np.clip(np.floor(min(a.y(), b.y())), 0, height))
    x1 = int(np.clip(np.ceil(max(a.x(), b.x())), 0, width))
    y1 = int(np.clip(np.ceil(max(a.y(), b.y())), 0, height))
    return x0, y0, x1 - x0, y1 - y0


class RectTool(QObject):
    """Drag a rectangle around an animal; emits ``finished((x, y, w, h))`` in the photo."""

    finished = Signal(tuple)
    MIN_SIZE = 4

    def __init__(self, canvas: ImageCanvas) -> None:
        super().__init__(canvas)
        self._canvas = canvas
        self._start: QPointF | None = None
        self._item = QGraphicsRectItem()
        self._item.setPen(cosmetic_pen(QColor(255, 210, 60), 1.5, Qt.PenStyle.DashLine))
        self._item.setVisible(False)
        canvas.add_item(self._item, z=20)

    def press(self, pos: QPointF, event: QMouseEvent) -> None:
        self._start = pos
        self._item.setRect(QRectF(pos, pos))
        self._item.setVisible(True)

    def move(self, pos: QPointF, event: QMouseEvent) -> None:
        if self._start is not None:
            self._item.setRect(QRectF(self._start, pos).normalized())

    def release(self, pos: QPointF, event: QMouseEvent) -> None:
        start, self._start = self._start, None
        self._item.setVisible(False)
        if start is None:
            return
        rect = _clamp_rect(start, pos, *self._canvas.image_size())
        if rect[2] >= self.MIN_SIZE and rect[3] >= self.MIN_SIZE:
            self.finished.emit(rect)

    def cursor_radius(self) -> float:
        return 0.0


class StrokeTool(QObject):
    """Paint a stroke of ``radius`` image pixels; emits ``finished(points_xy (N, 2))``."""

    finished = Signal(object)

    def __init__(self, canvas: ImageCanvas, kind: StrokeKind, radius: float) -> None:
        super().__init__(canvas)
        self._canvas = canvas
        self.kind = kind
        self.radius = float(radius)
        self._points: list[tuple[float, float]] = []
        self._item = QGraphicsPathItem()
        self._item.setVisible(False)
        canvas.add_item(self._item, z=30)

    def press(self, pos: QPointF, event: QMouseEvent) -> None:
        self._points = [(pos.x(), pos.y())]
        color = QColor(self.kind.color)
        color.setAlpha(170)
        pen = QPen(color, 2 * self.radius, Qt.PenStyle.SolidLine, Qt.PenCapStyle.RoundCap)
        pen.setJoinStyle(Qt.PenJoinStyle.RoundJoin)
        self._item.setPen(pen)
        self._redraw()
        self._item.setVisible(True)

    def move(self, pos: QPointF, event: QMouseEvent) -> None:
        if self._points:
            self._points.append((pos.x(), pos.y()))
            self._redraw()

    def release(self, pos: QPointF, event: QMouseEvent) -> None:
        points, self._points = self._points, []
        self._item.setVisible(False)
        if points:
            self.finished.emit(np.asarray(points, np.float64))

    def cursor_radius(self) -> float:
        return self.radius

    def _redraw(self) -> None:
        path = QPainterPath(QPointF(*self._points[0]))
        if len(self._points) == 1:
            path.lineTo(QPointF(self._points[0][0] + 0.01, self._points[0][1]))
        for x, y in self._points[1:]:
            path.lineTo(QPointF(x, y))
        self._item.setPath(path)


class PolygonTool(QObject):
    """Click vertices (or drag a freehand lasso); emits ``finished(points_xy, subtract)``.

    A click near the first vertex, a double click or ``close()`` (Enter) closes the
    polygon; ``undo_point()`` (Backspace) removes the last vertex; ``cancel()`` (Esc)
    drops it. Holding Ctrl or using the right button subtracts the region from the mask.
    """

    finished = Signal(object, bool)

    def __init__(self, canvas: ImageCanvas) -> None:
        super().__init__(canvas)
        self._canvas = canvas
        self._points: list[tuple[float, float]] = []
        self._subtract = False
        self._dragging = False
        self._press_pos: QPointF | None = None
        self._item = QGraphicsPathItem()
        self._item.setPen(cosmetic_pen(QColor(255, 210, 60), 1.5))
        canvas.add_item(self._item, z=30)

    @property
    def points(self) -> list[tuple[float, float]]:
        return list(self._points)

    def press(self, pos: QPointF, event: QMouseEvent) -> None:
        if not self._points:
            self._subtract = bool(
                event.modifiers() & Qt.KeyboardModifier.ControlModifier
                or event.button() == Qt.MouseButton.RightButton
            )
        elif self._near_first(pos) and len(self._points) >= 3:
            self.close()
            return
        self._press_pos = pos
        self._dragging = False
        self._points.append((pos.x(), pos.y()))
        self._redraw()

    def move(self, pos: QPointF, event: QMouseEvent) -> None:
        if self._press_pos is None:
            return
        last = QPointF(*self._points[-1])
        step = (pos - last).manhattanLength() * self._canvas.zoom()
        if step >= LASSO_MIN_STEP_PX:
            self._dragging = True
            self._points.append((pos.x(), pos.y()))
            self._redraw()

    def release(self, pos: QPointF, event: QMouseEvent) -> None:
        self._press_pos = None
        if self._dragging:
            self._dragging = False
            self.close()

    def close(self) -> None:
        """Finish the polygon (needs three vertices)."""
        points, self._points = self._points, []
        self._redraw()
        if len(points) >= 3:
            self.finished.emit(np.asarray(points, np.float64), self._subtract)

    def undo_point(self) -> None:
        """Remove the last vertex while drawing."""
        if self._points:
            self._points.pop()
            self._redraw()

    def cancel(self) -> None:
        """Drop the polygon being drawn."""
        self._points = []
        self._redraw()

    def cursor_radius(self) -> float:
        return 0.0

    def _near_first(self, pos: QPointF) -> bool:
        first = QPointF(*self._points[0])
        return (pos - first).manhattanLength() * self._canvas.zoom() <= CLOSE_DISTANCE_PX

    def _redraw(self) -> None:
        path = QPainterPath()
        if self._points:
            path.moveTo(QPointF(*self._points[0]))
            for x, y in self._points[1:]:
                path.lineTo(QPointF(x, y))
        self._item.setPath(path)


class LassoTool(PolygonTool):
    """``PolygonTool`` for the edge-snapping lasso: click along the outline; the
    controller joins the clicks along the photo's edges (``snapping.snap_lasso``)."""

    def __init__(self, canvas: ImageCanvas) -> None:
        super().__init__(canvas)
        self._item.setPen(cosmetic_pen(QColor(90, 220, 255), 1.5))

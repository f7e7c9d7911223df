"""ImageCanvas: a zoomable, pannable photo view whose scene units are image pixels.

The photo item sits at (0, 0), so a scene point *is* an image (x, y) in pixels. The wheel
zooms at the cursor, a middle drag or Space + left drag pans, ``fit_to_window`` shows the
whole photo. What a left drag means is up to the active ``CanvasTool`` (rectangle,
strokes, polygon...): the canvas hands it scene positions and knows nothing of cutting.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt, Signal
from PySide6.QtGui import (
    QBrush,
    QColor,
    QImage,
    QKeyEvent,
    QMouseEvent,
    QPainter,
    QPen,
    QPixmap,
    QResizeEvent,
    QWheelEvent,
)
from PySide6.QtWidgets import (
    QGraphicsEllipseItem,
    QGraphicsItem,
    QGraphicsPixmapItem,
    QGraphicsScene,
    QGraphicsView,
    QWidget,
)

from herdstudio.gui.imaging import to_qpixmap

MIN_ZOOM, MAX_ZOOM = 0.02, 40.0
WHEEL_STEP = 1.25
BACKGROUND = QColor(38, 40, 44)


class CanvasTool(Protocol):
    """What the canvas asks of the active tool; positions are scene (= image) pixels."""

    def press(self, pos: QPointF, event: QMouseEvent) -> None: ...
    def move(self, pos: QPointF, event: QMouseEvent) -> None: ...
    def release(self, pos: QPointF, event: QMouseEvent) -> None: ...
    def cursor_radius(self) -> float:
        """Radius of the size cursor to show in image pixels, 0 for none."""
        ...


class ImageCanvas(QGraphicsView):
    """A QGraphicsView of one photo plus named overlay layers, in image-pixel coordinates.

    Signals: ``zoom_changed(factor)``, ``hovered(x, y)`` in image pixels.
    """

    zoom_changed = Signal(float)
    hovered = Signal(float, float)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setScene(QGraphicsScene(self))
        self.setRenderHint(QPainter.RenderHint.SmoothPixmapTransform, True)
        self.setTransformationAnchor(QGraphicsView.ViewportAnchor.NoAnchor)
        self.setResizeAnchor(QGraphicsView.ViewportAnchor.AnchorViewCenter)
        self.setBackgroundBrush(QBrush(BACKGROUND))
        self.setFrameShape(QGraphicsView.Shape.NoFrame)
        self.setMouseTracking(True)
        self.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.setVerticalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self._fitted = True
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        self._image_item = QGraphicsPixmapItem()
        self._image_item.setTransformationMode(Qt.TransformationMode.SmoothTransformation)
        self.scene().addItem(self._image_item)
        self._layers: dict[str, QGraphicsPixmapItem] = {}
        self._size_cursor = QGraphicsEllipseItem()
        self._size_cursor.setPen(cosmetic_pen(QColor(255, 255, 255), 1.5))
        self._size_cursor.setZValue(1000)
        self._size_cursor.setVisible(False)
        self.scene().addItem(self._size_cursor)
        self.tool: CanvasTool | None = None
        self._space_held = False
        self._pan_from: QPointF | None = None
        self._tool_dragging = False

    # -- content -------------------------------------------------------------------

    def set_image(self, image: np.ndarray | None, shown: QImage | None = None) -> None:
        """Show ``image`` (uint8 RGB/RGBA/gray) as the photo, or nothing; keeps the zoom.
        ``shown`` is its ``imaging.display_image``, made off the GUI thread."""
        if image is None:
            self._image_item.setPixmap(to_qpixmap(np.zeros((1, 1), np.uint8)))
            self._image_item.setVisible(False)
            self.scene().setSceneRect(QRectF(0, 0, 1, 1))
            return
        self._image_item.setPixmap(to_qpixmap(image) if shown is None else QPixmap.fromImage(shown))
        self._image_item.setVisible(True)
        height, width = image.shape[:2]
        margin = max(width, height) * 0.05
        self.scene().setSceneRect(QRectF(-margin, -margin, width + 2 * margin, height + 2 * margin))

    def image_size(self) -> tuple[int, int]:
        """(width, height) of the photo shown, (0, 0) if none."""
        if not self._image_item.isVisible():
            return 0, 0
        pixmap = self._image_item.pixmap()
        return pixmap.width(), pixmap.height()

    def set_layer(
        self, name: str, rgba: np.ndarray | None, offset: tuple[int, int] = (0, 0), z: float = 1
    ) -> None:
        """Show an RGBA array as overlay ``name`` with its top-left at image ``offset``."""
        item = self._layers.get(name)
        if rgba is None:
            if item is not None:
                item.setVisible(False)
            return
        if item is None:
            item = QGraphicsPixmapItem()
            item.setTransformationMode(Qt.TransformationMode.FastTransformation)
            self.scene().addItem(item)
            self._layers[name] = item
        item.setPixmap(to_qpixmap(rgba))
        item.setOffset(float(offset[0]), float(offset[1]))
        item.setZValue(z)
        item.setVisible(True)

    def layer(self, name: str) -> QGraphicsPixmapItem | None:
        """The overlay item of that name, if it was ever set."""
        return self._layers.get(name)

    def add_item(self, item: QGraphicsItem, z: float = 10) -> QGraphicsItem:
        """Add a vector overlay (rectangle, stroke path...) drawn above the layers."""
        item.setZValue(z)
        self.scene().addItem(item)
        return item

    # -- zoom ----------------------------------------------------------------------

    def zoom(self) -> float:
        """The current scale: screen pixels per image pixel."""
        return self.transform().m11()

    def zoom_by(self, factor: float, anchor: QPointF | None = None) -> None:
        """Scale by ``factor`` keeping the image point under ``anchor`` (viewport px) still."""
        target = min(MAX_ZOOM, max(MIN_ZOOM, self.zoom() * factor))
        factor = target / self.zoom()
        if abs(factor - 1.0) < 1e-9:
            return
        anchor = anchor if anchor is not None else QPointF(self.viewport().rect().center())
        fixed = self.mapToScene(anchor.toPoint())
        self._fitted = False
        self.scale(factor, factor)
        drift = QPointF(self.mapFromScene(fixed)) - anchor
        hbar, vbar = self.horizontalScrollBar(), self.verticalScrollBar()
        hbar.setValue(hbar.value() + round(drift.x()))
        vbar.setValue(vbar.value() + round(drift.y()))
        self.zoom_changed.emit(self.zoom())

    def set_zoom(self, factor: float) -> None:
        """Set an absolute scale (1.0 = one screen pixel per image pixel)."""
        self.zoom_by(factor / self.zoom())

    def fit_to_window(self) -> None:
        """Show the whole photo, as large as the view allows."""
        width, height = self.image_size()
        self._fitted = True
        if width and height:
            self.fitInView(QRectF(0, 0, width, height), Qt.AspectRatioMode.KeepAspectRatio)
            self.zoom_changed.emit(self.zoom())

    def resizeEvent(self, event: QResizeEvent) -> None:
        super().resizeEvent(event)
        if self._fitted:  # until the user zooms, the photo follows the window size
            self.fit_to_window()

    def wheelEvent(self, event: QWheelEvent) -> None:
        steps = event.angleDelta().y() / 120.0
        if steps:
            self.zoom_by(WHEEL_STEP**steps, event.position())
        event.accept()

    # -- pan and tools ---------------------------------------------------------------

    def keyPressEvent(self, event: QKeyEvent) -> None:
        if event.key() == Qt.Key.Key_Space and not event.isAutoRepeat():
            self._space_held = True
            self.viewport().setCursor(Qt.CursorShape.OpenHandCursor)
            event.accept()
            return
        super().keyPressEvent(event)

    def keyReleaseEvent(self, event: QKeyEvent) -> None:
        if event.key() == Qt.Key.Key_Space and not event.isAutoRepeat():
            self._space_held = False
            self.viewport().unsetCursor()
            event.accept()
            return
        super().keyReleaseEvent(event)

    def mousePressEvent(self, event: QMouseEvent) -> None:
        button = event.button()
        left = button == Qt.MouseButton.LeftButton
        if button == Qt.MouseButton.MiddleButton or (left and self._space_held):
            self._pan_from = event.position()
            self.viewport().setCursor(Qt.CursorShape.ClosedHandCursor)
        elif self.tool is not None and button in (
            Qt.MouseButton.LeftButton,
            Qt.MouseButton.RightButton,
        ):
            self._tool_dragging = True
            self.tool.press(self._scene_pos(event), event)
        event.accept()

    def mouseMoveEvent(self, event: QMouseEvent) -> None:
        pos = self._scene_pos(event)
        self.hovered.emit(pos.x(), pos.y())
        if self._pan_from is not None:
            delta = event.position() - self._pan_from
            self._pan_from = event.position()
            hbar, vbar = self.horizontalScrollBar(), self.verticalScrollBar()
            hbar.setValue(hbar.value() - round(delta.x()))
            vbar.setValue(vbar.value() - round(delta.y()))
        elif self._tool_dragging and self.tool is not None:
            self.tool.move(pos, event)
        self._update_size_cursor(pos)
        event.accept()

    def mouseReleaseEvent(self, event: QMouseEvent) -> None:
        if self._pan_from is not None:
            self._pan_from = None
            if self._space_held:
                self.viewport().setCursor(Qt.CursorShape.OpenHandCursor)
            else:
                self.viewport().unsetCursor()
        elif self._tool_dragging and self.tool is not None:
            self._tool_dragging = False
            self.tool.release(self._scene_pos(event), event)
        event.accept()

    def leaveEvent(self, event: object) -> None:
        self._size_cursor.setVisible(False)
        super().leaveEvent(event)  # type: ignore[arg-type]

    def refresh_size_cursor(self) -> None:
        """Redraw the brush-size cursor after the tool or its size changed."""
        pos = self.mapToScene(self.viewport().mapFromGlobal(self.cursor().pos()))
        self._update_size_cursor(pos)

    def size_cursor(self) -> QGraphicsEllipseItem:
        """The circle that previews the brush or eraser size under the mouse."""
        return self._size_cursor

    def _update_size_cursor(self, pos: QPointF) -> None:
        radius = self.tool.cursor_radius() if self.tool is not None else 0.0
        if radius <= 0:
            self._size_cursor.setVisible(False)
            return
        self._size_cursor.setRect(
            QRectF(pos.x() - radius, pos.y() - radius, 2 * radius, 2 * radius)
        )
        self._size_cursor.setVisible(True)

    def _scene_pos(self, event: QMouseEvent) -> QPointF:
        return self.mapToScene(event.position().toPoint())


def cosmetic_pen(color: QColor, width: float, style: Qt.PenStyle = Qt.PenStyle.SolidLine) -> QPen:
    """A pen whose width is in screen pixels whatever the zoom."""
    pen = QPen(color, width, style)
    pen.setCosmetic(True)
    return pen

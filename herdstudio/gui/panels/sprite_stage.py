"""A widget that shows one animation frame: sprite layers, an optional skeleton, a caption.

The stage only paints what it is given: the playback panel decides which sprites, with
what opacity, and where the skeleton's bone outlines lie (in sprite-canvas pixels).
Sprites are scaled to fit the widget, keeping their aspect ratio, or shown at a whole
zoom with nearest-neighbour pixels (``set_zoom``), on a transparency checkerboard.
"""

from __future__ import annotations

from collections.abc import Sequence

from PySide6.QtCore import QPointF, QRectF, QSize, Qt
from PySide6.QtGui import QBrush, QColor, QImage, QPainter, QPaintEvent, QPen, QPixmap, QPolygonF
from PySide6.QtWidgets import QSizePolicy, QWidget

CHECKER = (QColor(58, 61, 67), QColor(78, 81, 88))
"""The two greys of the transparency checkerboard behind the sprites."""
CHECKER_SQUARE = 8
MAX_ZOOM = 2.0
"""Sprites are enlarged at most this much (beyond it they only get blurry)."""
SKELETON_COLOR = QColor(90, 200, 255)
CAPTION_COLOR = QColor(200, 204, 210)


class SpriteStage(QWidget):
    """Paints ``layers`` (QImage, opacity) of one canvas size, plus bone outlines."""

    def __init__(self, title: str = "", parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.title = title
        self.caption = ""
        self.layers: list[tuple[QImage, float]] = []
        self.canvas_size = QSize(0, 0)
        self.outlines: list[QPolygonF] = []
        self.joints: list[QPointF] = []
        self.zoom = 0
        """Whole-pixel zoom (nearest neighbour, as in Aseprite); 0 fits the stage."""
        self.setMinimumSize(160, 160)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)

    def show_frame(
        self,
        layers: Sequence[tuple[QImage, float]],
        caption: str = "",
        outlines: Sequence[QPolygonF] = (),
        joints: Sequence[QPointF] = (),
    ) -> None:
        """Show these layers (all of one canvas size) and bone outlines, then repaint."""
        self.layers = [(image, opacity) for image, opacity in layers if opacity > 0.003]
        if layers:
            sizes = [image.size() for image, _ in layers]
            self.canvas_size = QSize(max(s.width() for s in sizes), max(s.height() for s in sizes))
        self.caption = caption
        self.outlines = list(outlines)
        self.joints = list(joints)
        self.update()

    def set_zoom(self, zoom: int) -> None:
        """Show the sprites at ``zoom`` whole pixels per sprite pixel (0: fit)."""
        self.zoom = int(zoom)
        self.update()

    def target_rect(self) -> QRectF:
        """Where the canvas is drawn in the widget (aspect kept, centred, with a margin)."""
        area = QRectF(self.rect()).adjusted(8, 26, -8, -8)
        width, height = self.canvas_size.width(), self.canvas_size.height()
        if width <= 0 or height <= 0 or area.width() <= 0 or area.height() <= 0:
            return area
        scale = self.zoom or min(area.width() / width, area.height() / height, MAX_ZOOM)
        w, h = width * scale, height * scale
        return QRectF(area.center().x() - w / 2, area.center().y() - h / 2, w, h)

    def paintEvent(self, event: QPaintEvent) -> None:
        painter = QPainter(self)
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        painter.setRenderHint(QPainter.RenderHint.SmoothPixmapTransform, not self.zoom)
        painter.fillRect(self.rect(), self.palette().base())
        target = self.target_rect()
        painter.save()
        painter.setClipRect(self.rect().adjusted(0, 24, 0, 0))
        painter.setBrushOrigin(target.topLeft())
        painter.fillRect(target, checkerboard())
        for image, opacity in self.layers:
            painter.setOpacity(min(1.0, opacity))
            painter.drawImage(target, image)
        painter.setOpacity(1.0)
        if self.outlines or self.joints:
            self._paint_skeleton(painter, target)
        painter.restore()
        painter.setPen(CAPTION_COLOR)
        font = painter.font()
        font.setBold(True)
        painter.setFont(font)
        text = f"{self.title}   {self.caption}".strip()
        painter.drawText(QRectF(10, 4, self.width() - 20, 20), Qt.AlignmentFlag.AlignLeft, text)
        painter.end()

    def _paint_skeleton(self, painter: QPainter, target: QRectF) -> None:
        if self.canvas_size.width() <= 0:
            return
        scale = target.width() / self.canvas_size.width()
        painter.save()
        painter.translate(target.topLeft())
        painter.scale(scale, scale)
        pen = QPen(SKELETON_COLOR, 1.6 / scale)
        painter.setPen(pen)
        fill = QColor(SKELETON_COLOR)
        fill.setAlpha(40)
        painter.setBrush(fill)
        for polygon in self.outlines:
            painter.drawPolygon(polygon)
        painter.setBrush(QColor("white"))
        radius = 2.5 / scale
        for point in self.joints:
            painter.drawEllipse(point, radius, radius)
        painter.restore()


def checkerboard() -> QBrush:
    """A brush of ``CHECKER_SQUARE``-pixel grey squares: transparency, as in Aseprite."""
    side = CHECKER_SQUARE
    tile = QPixmap(2 * side, 2 * side)
    tile.fill(CHECKER[0])
    painter = QPainter(tile)
    painter.fillRect(side, 0, side, side, CHECKER[1])
    painter.fillRect(0, side, side, side, CHECKER[1])
    painter.end()
    return QBrush(tile)


def compose_aligned(layers: list[tuple[QImage, float, QPointF]]) -> QImage:
    """Sprites of different canvases added with weights, their anchors on one point.

    The layers are summed (premultiplied, ``CompositionMode_Plus``), so weights that add
    up to 1 give a true cross-fade, as in the 2.5D view.
    """
    left = max((a.x() for _, _, a in layers), default=0.0)
    top = max((a.y() for _, _, a in layers), default=0.0)
    right = max((i.width() - a.x() for i, _, a in layers), default=1.0)
    bottom = max((i.height() - a.y() for i, _, a in layers), default=1.0)
    size = (max(1, round(left + right)), max(1, round(top + bottom)))
    out = QImage(*size, QImage.Format.Format_ARGB32_Premultiplied)
    out.fill(0)
    painter = QPainter(out)
    painter.setCompositionMode(QPainter.CompositionMode.CompositionMode_Plus)
    for image, weight, anchor in layers:
        if weight > 0.003:
            painter.setOpacity(min(1.0, weight))
            painter.drawImage(QPointF(left - anchor.x(), top - anchor.y()), image)
    painter.end()
    return out

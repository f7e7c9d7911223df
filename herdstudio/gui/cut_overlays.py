"""Drawing the cut panel's state over the photo: the draft and the accepted snapshots."""

from __future__ import annotations

from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QColor, QPainterPath, QPen
from PySide6.QtWidgets import QGraphicsItemGroup, QGraphicsPathItem, QGraphicsRectItem

from herdstudio.core.project.model import Project
from herdstudio.gui.canvas import ImageCanvas, cosmetic_pen
from herdstudio.gui.cut_draft import Draft
from herdstudio.gui.cut_tools import STROKE_KINDS
from herdstudio.gui.imaging import mask_overlay

PROPOSAL_COLOR = QColor(64, 160, 255)
SNAPSHOT_COLOR = QColor(80, 220, 140)
SELECTED_COLOR = QColor(255, 200, 40)
LABEL_KIND = {"bg": "bg", "fg": "fg", "probable_bg": "probable_bg", "probable_fg": "probable_fg"}


class CutOverlays:
    """Keeps the canvas overlays in step with the draft and the view's snapshots."""

    def __init__(self, canvas: ImageCanvas) -> None:
        self.canvas = canvas
        self._rect = QGraphicsRectItem()
        self._rect.setPen(cosmetic_pen(QColor(255, 210, 60), 1.5, Qt.PenStyle.DashLine))
        self._rect.setVisible(False)
        canvas.add_item(self._rect, z=15)
        self._strokes = QGraphicsItemGroup()
        canvas.add_item(self._strokes, z=14)
        self._snapshot_layers: set[str] = set()

    def show_draft(self, draft: Draft | None) -> None:
        """Draw the proposal mask, the rectangle and the strokes of ``draft``."""
        if (
            draft is not None
            and draft.mask is not None
            and draft.bbox is not None
            and draft.mask.size
        ):
            self.canvas.set_layer(
                "proposal", mask_overlay(draft.mask, PROPOSAL_COLOR, alpha=120), draft.bbox[:2], z=5
            )
        else:
            self.canvas.set_layer("proposal", None)
        if draft is not None and draft.rect is not None:
            self._rect.setRect(QRectF(*draft.rect))
            self._rect.setVisible(True)
        else:
            self._rect.setVisible(False)
        for item in self._strokes.childItems():
            self._strokes.removeFromGroup(item)
            self.canvas.scene().removeItem(item)
        for kind, payload in draft.strokes if draft is not None else ():
            if kind == "polygon":
                continue
            self._strokes.addToGroup(self._stroke_item(kind, payload))

    @staticmethod
    def _stroke_item(kind: str, stroke: object) -> QGraphicsPathItem:
        label = stroke.label  # type: ignore[attr-defined]
        name = LABEL_KIND[label] if kind == "label" else ("brush" if label == "fg" else "eraser")
        color = QColor(STROKE_KINDS[name].color)
        color.setAlpha(150 if kind == "label" else 70)
        points = stroke.points_xy  # type: ignore[attr-defined]
        path = QPainterPath(QPointF(*points[0]))
        path.lineTo(QPointF(points[0][0] + 0.01, points[0][1]))
        for x, y in points[1:]:
            path.lineTo(QPointF(x, y))
        item = QGraphicsPathItem(path)
        pen = QPen(color, 2 * stroke.radius, Qt.PenStyle.SolidLine, Qt.PenCapStyle.RoundCap)  # type: ignore[attr-defined]
        pen.setJoinStyle(Qt.PenJoinStyle.RoundJoin)
        item.setPen(pen)
        return item

    def show_snapshots(
        self, project: Project, view_id: str | None, selected: str, hidden: str | None
    ) -> None:
        """Tint the view's accepted snapshots; outline the selected one."""
        shown = set()
        for snapshot in project.snapshots_of(view_id) if view_id else []:
            if snapshot.id == hidden:
                continue
            name = f"snapshot:{snapshot.id}"
            is_selected = snapshot.id == selected
            color = SELECTED_COLOR if is_selected else SNAPSHOT_COLOR
            alpha = 60 if is_selected else (25 if snapshot.excluded else 45)
            self.canvas.set_layer(
                name,
                mask_overlay(snapshot.mask, color, alpha=alpha),
                snapshot.bbox[:2],
                z=3 if is_selected else 2,
            )
            shown.add(name)
        for name in self._snapshot_layers - shown:
            self.canvas.set_layer(name, None)
        self._snapshot_layers = shown

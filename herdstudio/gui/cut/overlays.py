"""Drawing the cut panel's state over the photo: the draft, the accepted snapshots, proposals.

Each accepted cut-out has its own colour (``PALETTE``, by its id, so it keeps it for
life) and its name at its box, on a dark backdrop. Its tint is rendered once, at screen
resolution (a mask of a 24 MP photo is reduced so the photo's longer side is
``OVERLAY_SIDE`` pixels and the item scaled back up), and cached per snapshot: selection,
dimming and the draft only change an item's opacity and outline, so an Accept redraws
one new pixmap, whatever the herd's size. Proposals are dashed boxes.
"""

from __future__ import annotations

import math
import re
import zlib
from dataclasses import dataclass

import cv2
import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QBrush, QColor, QPainter, QPainterPath, QPen
from PySide6.QtWidgets import (
    QGraphicsItem,
    QGraphicsItemGroup,
    QGraphicsPathItem,
    QGraphicsPixmapItem,
    QGraphicsRectItem,
    QGraphicsSimpleTextItem,
)

from herdstudio.core.project.model import Project, Snapshot
from herdstudio.gui.canvas import ImageCanvas, cosmetic_pen
from herdstudio.gui.cut.draft import Draft
from herdstudio.gui.cut.tools import STROKE_KINDS
from herdstudio.gui.imaging import mask_overlay, to_qpixmap

PROPOSAL_COLOR = QColor(64, 160, 255)
PALETTE = tuple(
    QColor(c)
    for c in (
        "#50dc8c", "#ff8c42", "#c77dff", "#ffd23f", "#3bceac", "#ff5d8f",
        "#7bdff2", "#b5e48c", "#f4a261", "#9d8df1", "#e9ff70", "#f15bb5",
    )
)  # fmt: skip
"""One colour per cut-out, by the number in its id (``color_of``)."""
OVERLAY_SIDE = 2560
"""Snapshot tints are rendered so that the photo's longer side is at most this many pixels."""
RENDER_CHUNK = 8
"""New snapshot tints rendered per ``show_snapshots`` call (the photo of a big herd arrives
with all of them to render)."""
DIMMED = 0.3
"""Opacity of the other cut-outs while a cut is in progress."""
LABEL_KIND = {"bg": "bg", "fg": "fg", "probable_bg": "probable_bg", "probable_fg": "probable_fg"}


def color_of(snapshot_id: str) -> QColor:
    """A snapshot's colour, from its id: the same for its whole life (a delete of another
    snapshot never recolours it)."""
    digits = re.search(r"(\d+)$", snapshot_id)
    number = int(digits.group(1)) - 1 if digits else zlib.crc32(snapshot_id.encode())
    return PALETTE[number % len(PALETTE)]


class LabelItem(QGraphicsSimpleTextItem):
    """A snapshot's name at its box, on a dark backdrop so it reads on any photo."""

    BACKDROP = QColor(0, 0, 0, 170)

    def boundingRect(self) -> QRectF:  # noqa: N802 - Qt's name
        return super().boundingRect().adjusted(-3, -1, 3, 1)

    def paint(self, painter: QPainter, option: object, widget: object = None) -> None:
        painter.setPen(Qt.PenStyle.NoPen)
        painter.setBrush(self.BACKDROP)
        painter.drawRoundedRect(self.boundingRect(), 3, 3)
        super().paint(painter, option, widget)


@dataclass
class _Shown:
    """The scene items of one snapshot and what they were rendered from."""

    key: tuple[int, str]
    tint: QGraphicsPixmapItem
    frame: QGraphicsRectItem
    label: QGraphicsSimpleTextItem
    outline: QGraphicsPixmapItem | None = None
    """The mask's outline alone (rendered the first time "outline only" is on)."""


class CutOverlays:
    """Keeps the canvas overlays in step with the draft, the snapshots and the proposals.

    ``renders`` counts snapshot tints rendered (the cache's work), for tests and benchmarks.
    """

    def __init__(self, canvas: ImageCanvas) -> None:
        self.canvas = canvas
        self._rect = QGraphicsRectItem()
        self._rect.setPen(cosmetic_pen(QColor(255, 210, 60), 1.5, Qt.PenStyle.DashLine))
        self._rect.setVisible(False)
        canvas.add_item(self._rect, z=15)
        self._strokes = QGraphicsItemGroup()
        canvas.add_item(self._strokes, z=14)
        self._shown: dict[str, _Shown] = {}
        self.proposal_items: list[QGraphicsRectItem] = []
        self.renders = 0
        self.drawn_all = True
        """Whether the last ``show_snapshots`` drew every snapshot (see ``RENDER_CHUNK``)."""
        self.photo_side = 0
        self.opacity = 1.0
        """How strongly the masks are drawn (the mask display controls' slider)."""
        self.outline_only = False
        self.hidden_ids: set[str] = set()
        """Snapshots the user hid (their mask, box and name are not drawn)."""

    # -- the draft -------------------------------------------------------------------

    def show_draft(self, draft: Draft | None) -> None:
        """Draw the proposal mask, the rectangle and the strokes of ``draft``."""
        if draft is not None and draft.mask is not None and draft.bbox is not None:
            if draft.mask.size:
                layer = mask_overlay(draft.mask, PROPOSAL_COLOR, alpha=120)
                self.canvas.set_layer("proposal", layer, draft.bbox[:2], z=5)
            else:
                self.canvas.set_layer("proposal", None)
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
        radius = stroke.radius  # type: ignore[attr-defined]
        pen = QPen(color, 2 * radius, Qt.PenStyle.SolidLine, Qt.PenCapStyle.RoundCap)
        pen.setJoinStyle(Qt.PenJoinStyle.RoundJoin)
        item.setPen(pen)
        return item

    # -- snapshots -------------------------------------------------------------------

    def _factor(self) -> int:
        """Photo pixels per overlay pixel (1 for photos under ``OVERLAY_SIDE``)."""
        return max(1, math.ceil(self.photo_side / OVERLAY_SIDE))

    def _render(self, snapshot: Snapshot, color: QColor, fill: int = 70) -> QGraphicsPixmapItem:
        """The snapshot's tint (``fill`` alpha; 0: the outline only) as a pixmap item at
        overlay resolution."""
        self.renders += 1
        factor = self._factor()
        mask = snapshot.mask
        if factor > 1:
            size = (max(1, round(mask.shape[1] / factor)), max(1, round(mask.shape[0] / factor)))
            mask = cv2.resize(mask.astype(np.uint8) * 255, size, interpolation=cv2.INTER_AREA) > 127
        item = QGraphicsPixmapItem(to_qpixmap(mask_overlay(mask, color, alpha=fill)))
        item.setTransformationMode(Qt.TransformationMode.FastTransformation)
        item.setScale(snapshot.mask.shape[1] / mask.shape[1] if mask.shape[1] else 1.0)
        item.setPos(float(snapshot.bbox[0]), float(snapshot.bbox[1]))
        return item

    def _items(self, snapshot: Snapshot, color: QColor) -> _Shown:
        key = (id(snapshot.mask), color.name())
        shown = self._shown.get(snapshot.id)
        if shown is not None and shown.key == key:
            return shown
        if shown is not None:
            self._drop(snapshot.id)
        tint = self._render(snapshot, color)
        self.canvas.add_item(tint, z=2)
        frame = QGraphicsRectItem(QRectF(*snapshot.bbox))
        self.canvas.add_item(frame, z=3)
        label = LabelItem()
        label.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations)
        label.setBrush(QBrush(color))
        label.setPos(float(snapshot.bbox[0]), float(snapshot.bbox[1]))
        self.canvas.add_item(label, z=16)
        shown = _Shown(key, tint, frame, label)
        self._shown[snapshot.id] = shown
        return shown

    def _drop(self, snapshot_id: str) -> None:
        shown = self._shown.pop(snapshot_id)
        for item in (shown.tint, shown.frame, shown.label, shown.outline):
            if item is not None:
                self.canvas.scene().removeItem(item)

    def _outline(self, snapshot: Snapshot, shown: _Shown) -> QGraphicsPixmapItem:
        """The snapshot's outline-only item, rendered once when first needed."""
        if shown.outline is None:
            shown.outline = self._render(snapshot, QColor(color_of(snapshot.id)), fill=0)
            self.canvas.add_item(shown.outline, z=2)
        return shown.outline

    def show_snapshots(
        self,
        project: Project,
        view_id: str | None,
        selected: set[str],
        hidden: str | None,
        *,
        cutting: bool = False,
        flags: dict[str, tuple[str, ...]] | None = None,
    ) -> None:
        """Tint each of the view's snapshots in its own colour with its name at its box;
        outline the ``selected`` ones; dim all while ``cutting``; hide ``hidden`` and the
        ``hidden_ids``; ``opacity`` and ``outline_only`` say how the masks are drawn.
        Nothing is drawn before the photo is shown (tints are rendered at its resolution);
        at most ``RENDER_CHUNK`` new tints per call (``drawn_all`` False: call again)."""
        snapshots = project.snapshots_of(view_id) if view_id and self.photo_side else []
        for gone in set(self._shown) - {s.id for s in snapshots}:
            self._drop(gone)
        budget = RENDER_CHUNK
        self.drawn_all = True
        for snapshot in snapshots:
            shown = self._shown.get(snapshot.id)
            if shown is None or shown.key != (id(snapshot.mask), color_of(snapshot.id).name()):
                if budget == 0:  # the rest next time (``drawn_all``): a herd never freezes
                    self.drawn_all = False
                    continue
                budget -= 1
            shown = self._items(snapshot, color_of(snapshot.id))
            visible = snapshot.id != hidden and snapshot.id not in self.hidden_ids
            is_selected = snapshot.id in selected
            opacity = DIMMED if cutting else (0.45 if snapshot.excluded else 1.0)
            for item in (shown.frame, shown.label):
                item.setVisible(visible)
                item.setOpacity(opacity)
            mask_item = self._outline(snapshot, shown) if self.outline_only else shown.tint
            for item in (shown.tint, shown.outline):
                if item is not None:
                    item.setVisible(visible and item is mask_item)
                    item.setOpacity(opacity * self.opacity)
            color = QColor(color_of(snapshot.id))
            shown.frame.setPen(
                cosmetic_pen(color, 2.5 if is_selected else 1.0, Qt.PenStyle.SolidLine)
                if is_selected
                else QPen(Qt.PenStyle.NoPen)
            )
            marks = ", ".join((flags or {}).get(snapshot.id, ()))
            name = snapshot.name or snapshot.id
            shown.label.setText(f"{name} ⚠ {marks}" if marks else name)

    def snapshot_items(self, snapshot_id: str) -> _Shown | None:
        """The scene items of a snapshot (for tests and hit-testing)."""
        return self._shown.get(snapshot_id)

    # -- proposals -------------------------------------------------------------------

    def show_proposals(self, boxes: list[tuple[int, int, int, int]], focused: int) -> None:
        """Dashed boxes where other animals may be; the ``focused`` one drawn bolder."""
        while len(self.proposal_items) > len(boxes):
            self.canvas.scene().removeItem(self.proposal_items.pop())
        while len(self.proposal_items) < len(boxes):
            self.proposal_items.append(self.canvas.add_item(QGraphicsRectItem(), z=17))
        for index, (item, box) in enumerate(zip(self.proposal_items, boxes, strict=True)):
            item.setRect(QRectF(*box))
            width = 2.5 if index == focused else 1.2
            item.setPen(cosmetic_pen(QColor(120, 200, 255), width, Qt.PenStyle.DashLine))

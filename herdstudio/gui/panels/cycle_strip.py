"""A strip of snapshot thumbnails that the user reorders or empties by dragging.

The strip never moves its own items: a drag only reports what the user asked for
(``reordered`` with the new order, ``dragged_out`` with where the thumbnail was
dropped), the panel turns that into an undoable session edit, and the strip is rebuilt
from the model. So the model stays the one source of truth, and undo just works.
"""

from __future__ import annotations

from collections.abc import Sequence

from PySide6.QtCore import QPoint, QSize, Qt, Signal
from PySide6.QtGui import QColor, QKeyEvent, QMouseEvent, QPainter, QPaintEvent, QPen, QPixmap
from PySide6.QtWidgets import QApplication, QLabel, QListView, QListWidget, QListWidgetItem, QWidget

ID_ROLE = Qt.ItemDataRole.UserRole


def square(pixmap: QPixmap, side: int) -> QPixmap:
    """``pixmap`` centred on a transparent ``side``-pixel square, so that every caption of
    a strip sits at the same height whatever the thumbnail's shape."""
    if pixmap.isNull() or (pixmap.width() == side and pixmap.height() == side):
        return pixmap
    ratio = pixmap.devicePixelRatio()
    scaled = pixmap.scaled(
        QSize(side, side) * ratio,
        Qt.AspectRatioMode.KeepAspectRatio,
        Qt.TransformationMode.SmoothTransformation,
    )
    out = QPixmap(QSize(side, side) * ratio)
    out.setDevicePixelRatio(ratio)
    out.fill(Qt.GlobalColor.transparent)
    painter = QPainter(out)
    size = scaled.size() / ratio
    painter.drawPixmap(QPoint((side - size.width()) // 2, (side - size.height()) // 2), scaled)
    painter.end()
    return out


class ThumbStrip(QListWidget):
    """One row of thumbnails; ``reorderable`` strips show where a drop would land."""

    reordered = Signal(tuple)
    """The full new order of ids, after a drag or Ctrl+Left/Right inside the strip."""
    dragged_out = Signal(str, QPoint)
    """An id dropped outside the strip, and the global position of the drop."""
    delete_requested = Signal(str)
    """Delete or Backspace on the current thumbnail."""

    def __init__(
        self,
        *,
        reorderable: bool = True,
        icon: int = 64,
        placeholder: str = "",
        parent: QWidget | None = None,
    ):
        super().__init__(parent)
        self.reorderable = reorderable
        self.placeholder = placeholder
        self.setViewMode(QListView.ViewMode.IconMode)
        self.setFlow(QListView.Flow.LeftToRight)
        self.setWrapping(False)
        self.setMovement(QListView.Movement.Static)
        self.setDragEnabled(False)
        self.setResizeMode(QListView.ResizeMode.Adjust)
        self.setIconSize(QSize(icon, icon))
        self.setGridSize(QSize(icon + 14, icon + 22))
        self.setFixedHeight(icon + 44)
        self.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAsNeeded)
        self.setVerticalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self._press: tuple[str, QPoint] | None = None
        self._dragging = False
        self._gap: int | None = None
        self._ghost: QLabel | None = None

    def ids(self) -> tuple[str, ...]:
        """The ids shown, in strip order."""
        return tuple(self.item(i).data(ID_ROLE) for i in range(self.count()))

    def set_items(self, entries: Sequence[tuple[str, str, QPixmap, str]]) -> None:
        """Show ``(id, caption, thumbnail, tooltip)`` entries, keeping the current id."""
        current = self.currentItem().data(ID_ROLE) if self.currentItem() else None
        self.clear()
        for snapshot_id, caption, pixmap, tooltip in entries:
            item = QListWidgetItem(square(pixmap, self.iconSize().height()), caption)
            item.setData(ID_ROLE, snapshot_id)
            item.setToolTip(tooltip)
            item.setTextAlignment(Qt.AlignmentFlag.AlignHCenter)
            self.addItem(item)
            if snapshot_id == current:
                self.setCurrentItem(item)

    def gap_at(self, pos: QPoint) -> int:
        """The insertion index (0..count) nearest to a viewport position."""
        gap = 0
        for row in range(self.count()):
            if self.visualItemRect(self.item(row)).center().x() < pos.x():
                gap = row + 1
        return gap

    def global_gap(self, global_pos: QPoint) -> int | None:
        """The insertion index under a global position, or None if it is outside."""
        pos = self.viewport().mapFromGlobal(global_pos)
        return self.gap_at(pos) if self.viewport().rect().contains(pos) else None

    def mousePressEvent(self, event: QMouseEvent) -> None:
        super().mousePressEvent(event)
        item = self.itemAt(event.position().toPoint())
        if event.button() == Qt.MouseButton.LeftButton and item is not None:
            self._press = (item.data(ID_ROLE), event.position().toPoint())

    def mouseMoveEvent(self, event: QMouseEvent) -> None:
        if self._press is None:
            super().mouseMoveEvent(event)
            return
        pos = event.position().toPoint()
        if not self._dragging:
            moved = (pos - self._press[1]).manhattanLength()
            if moved < QApplication.startDragDistance():
                return
            self._start_drag()
        inside = self.viewport().rect().contains(pos)
        self._gap = self.gap_at(pos) if inside and self.reorderable else None
        self._move_ghost(event.globalPosition().toPoint())
        self.viewport().update()

    def mouseReleaseEvent(self, event: QMouseEvent) -> None:
        press, dragging = self._press, self._dragging
        self._end_drag()
        if press is None or not dragging:
            super().mouseReleaseEvent(event)
            return
        pos = event.position().toPoint()
        if self.viewport().rect().contains(pos):
            if self.reorderable:
                self._emit_move(press[0], self.gap_at(pos))
        else:
            self.dragged_out.emit(press[0], event.globalPosition().toPoint())

    def keyPressEvent(self, event: QKeyEvent) -> None:
        item = self.currentItem()
        key, mods = event.key(), event.modifiers()
        if item is not None and key in (Qt.Key.Key_Delete, Qt.Key.Key_Backspace):
            self.delete_requested.emit(item.data(ID_ROLE))
        elif (
            item is not None
            and self.reorderable
            and mods & Qt.KeyboardModifier.ControlModifier
            and key in (Qt.Key.Key_Left, Qt.Key.Key_Right)
        ):
            row = self.row(item)
            target = row - 1 if key == Qt.Key.Key_Left else row + 2
            self._emit_move(item.data(ID_ROLE), max(0, min(self.count(), target)))
        else:
            super().keyPressEvent(event)

    def paintEvent(self, event: QPaintEvent) -> None:
        super().paintEvent(event)
        if self.count() == 0 and self.placeholder:
            painter = QPainter(self.viewport())
            painter.setPen(self.palette().placeholderText().color())
            painter.drawText(self.viewport().rect(), Qt.AlignmentFlag.AlignCenter, self.placeholder)
            painter.end()
        if self._gap is None or self.count() == 0:
            return
        rects = [self.visualItemRect(self.item(i)) for i in range(self.count())]
        x = rects[self._gap].left() - 3 if self._gap < len(rects) else rects[-1].right() + 3
        painter = QPainter(self.viewport())
        painter.setPen(QPen(self.palette().highlight().color(), 3))
        painter.drawLine(x, rects[0].top(), x, rects[0].bottom())
        painter.end()

    def _emit_move(self, snapshot_id: str, gap: int) -> None:
        order = list(self.ids())
        row = order.index(snapshot_id)
        order.pop(row)
        order.insert(gap - 1 if gap > row else gap, snapshot_id)
        if tuple(order) != self.ids():
            self.reordered.emit(tuple(order))

    def _start_drag(self) -> None:
        self._dragging = True
        items = [self.item(i) for i in range(self.count())]
        item = next(i for i in items if i.data(ID_ROLE) == self._press[0])
        self._ghost = QLabel(self.window())
        self._ghost.setPixmap(item.icon().pixmap(self.iconSize()))
        self._ghost.setAttribute(Qt.WidgetAttribute.WA_TransparentForMouseEvents)
        self._ghost.setStyleSheet(
            f"border: 2px solid {self.palette().highlight().color().name()};"
            f" background: {QColor(255, 255, 255, 60).name(QColor.NameFormat.HexArgb)};"
        )
        self._ghost.adjustSize()
        self._ghost.show()
        self.setCursor(Qt.CursorShape.ClosedHandCursor)

    def _move_ghost(self, global_pos: QPoint) -> None:
        if self._ghost is not None:
            pos = self.window().mapFromGlobal(global_pos)
            self._ghost.move(pos - self._ghost.rect().center())
            self._ghost.raise_()

    def _end_drag(self) -> None:
        if self._ghost is not None:
            self._ghost.deleteLater()
        self._press, self._dragging, self._gap, self._ghost = None, False, None, None
        self.unsetCursor()


_CAPTIONS = {
    "excluded by hand": "excluded",
    "not chosen by the optimizer": "unused",
    "seen from the front or from behind": "front/rear",
    "lying down": "lying",
    "only a piece": "piece",
    "much smaller than the herd": "calf?",
}


def shelf_caption(why: str) -> str:
    """A short caption for a left-out reason (the whole reason is the tooltip)."""
    head = why.split(":")[0]
    return _CAPTIONS.get(head, head)

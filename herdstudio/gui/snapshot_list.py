"""The snapshot list of the cut panel: thumbnails of one view's cut-outs and their verbs.

Select, rename (F2 or double-click the name), exclude from the ordering, fix the facing
(H: the animal faces the other way; ``facing_review.toggle_facing``), delete (asking first
when more than one is selected), and edit again (Enter or double-click). Every verb is one
undoable step through ``herdstudio.gui.edits`` and says what it did (``message``). A cut in
several pieces, touching the photo's border or much smaller than the herd's others carries
a badge (⚠) naming the flag; a facing that cannot be told or is unsure carries "⇄?".
"""

from __future__ import annotations

from PySide6.QtCore import QItemSelectionModel, QSize, Qt, QTimer, Signal
from PySide6.QtGui import QAction, QColor, QIcon, QKeySequence
from PySide6.QtWidgets import (
    QAbstractItemView,
    QHBoxLayout,
    QInputDialog,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QMessageBox,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from herdstudio.core.cut.accept import FLAG_TEXT, FlagMemo
from herdstudio.core.pose.facing_text import is_uncertain
from herdstudio.core.pose.heading import snapshot_heading
from herdstudio.core.project.disk.imageio import image_info
from herdstudio.core.project.model import Snapshot
from herdstudio.gui import edits
from herdstudio.gui.facing_review import toggle_facing
from herdstudio.gui.panels.thumbnails import Thumbnails, feed
from herdstudio.gui.session import Session

THUMB = 72
CHUNK = 3
"""Items whose flags, tooltip and thumbnail one event-loop turn fills in (a long list
fills in over a few turns, so opening a project never freezes the window)."""
UNSURE_TEXT = "facing uncertain: cannot tell, or the cues disagree"
ID_ROLE = Qt.ItemDataRole.UserRole


class SnapshotList(QWidget):
    """Thumbnails of the snapshots of one view, with select/rename/exclude/flip/delete.

    Signals: ``selected(snapshot_id)`` (the first selected, "" when none),
    ``selection(ids)`` (all selected), ``edit_requested(snapshot_id)``, ``message(text)``.
    ``flags`` maps each shown snapshot to its ``accept.snapshot_flags``, judged by
    ``flag_memo`` (pass the cut controller's, so the list and the status line share it).
    """

    selected = Signal(str)
    selection = Signal(list)
    filled = Signal()
    """Every item shows its flags (``flags`` is complete) and tooltip."""
    edit_requested = Signal(str)
    message = Signal(str)

    def __init__(
        self,
        session: Session,
        parent: QWidget | None = None,
        *,
        flag_memo: FlagMemo | None = None,
    ) -> None:
        super().__init__(parent)
        self.session = session
        self.view_id: str | None = None
        self.flags: dict[str, tuple[str, ...]] = {}
        self.flag_memo = flag_memo if flag_memo is not None else FlagMemo()
        self._photo_shapes: dict[str, tuple[int, int]] = {}
        self._thumbs = Thumbnails(THUMB)
        self._items: dict[str, QListWidgetItem] = {}
        self._todo: list[str] = []
        self._icons: list[str] = []
        """Items whose silhouette waits to become a thumbnail (``_on_photo``)."""
        self.title = QLabel("Snapshots")
        self.title.setObjectName("sectionTitle")
        self.list = QListWidget()
        self.list.setIconSize(QSize(THUMB, THUMB))
        self.list.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.list.setSpacing(2)
        self.list.setUniformItemSizes(True)
        self.list.itemSelectionChanged.connect(self._on_selection)
        self.list.itemDoubleClicked.connect(
            lambda item: self.edit_requested.emit(item.data(ID_ROLE))
        )
        self.actions_by_name: dict[str, QAction] = {}
        buttons = QHBoxLayout()
        buttons.setSpacing(2)
        for name, text, key, slot in (
            ("edit", "Edit again", "Return", self.edit_selected),
            ("rename", "Rename", "F2", self.rename_selected),
            ("flip", "Flip", "H", self.fix_facing_selected),
            ("exclude", "Exclude", "X", lambda: self.toggle_selected("excluded")),
            ("delete", "Delete", "Delete", self.delete_selected),
        ):
            action = QAction(text, self)
            action.setShortcut(QKeySequence(key))
            action.setShortcutContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
            action.setToolTip(f"{text} ({key})")
            action.triggered.connect(slot)
            self.list.addAction(action)
            self.actions_by_name[name] = action
            button = QToolButton()
            button.setDefaultAction(action)
            buttons.addWidget(button)
        self.actions_by_name["flip"].setToolTip(
            "Flip (H): the animal faces the other way; sets its facing by hand"
        )
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.title)
        layout.addWidget(self.list, 1)
        layout.addLayout(buttons)
        session.changed.connect(self._on_changed)
        session.project_replaced.connect(self.refresh)
        feed().ready.connect(self._on_photo)

    def set_view(self, view_id: str | None) -> None:
        """Show the snapshots of ``view_id``."""
        self.view_id = view_id
        self.refresh()

    def selected_ids(self) -> list[str]:
        return [item.data(ID_ROLE) for item in self.list.selectedItems()]

    def select(self, snapshot_id: str) -> None:
        """Select this one snapshot only (and scroll to it), as a file manager does."""
        for row in range(self.list.count()):
            item = self.list.item(row)
            if item.data(ID_ROLE) == snapshot_id:
                self.list.setCurrentItem(item, QItemSelectionModel.SelectionFlag.ClearAndSelect)
                self.list.scrollToItem(item)
                return

    def _photo_shape(self, view_id: str) -> tuple[int, int]:
        path = str(self.session.project.image_path(view_id))
        if path not in self._photo_shapes:
            try:
                info = image_info(path)
                self._photo_shapes[path] = (info.height, info.width)
            except Exception:  # noqa: BLE001 - a missing photo only loses the border flag
                self._photo_shapes[path] = (1 << 30, 1 << 30)
        return self._photo_shapes[path]

    def _shown(self) -> list[Snapshot]:
        project = self.session.project
        return project.snapshots_of(self.view_id) if self.view_id in project.views else []

    def refresh(self) -> None:
        """Rebuild the items from the project, keeping the selection: the names at once,
        their flags, tooltips and thumbnails ``CHUNK`` per event-loop turn (``filled``)."""
        keep = set(self.selected_ids())
        shown = self._shown()
        self.flag_memo.forget(self.session.project.snapshots)
        self.list.blockSignals(True)
        self.list.clear()
        self._items = {}
        for snapshot in shown:
            item = QListWidgetItem(self._text(snapshot))
            item.setData(ID_ROLE, snapshot.id)
            self.list.addItem(item)
            item.setSelected(snapshot.id in keep)
            self._items[snapshot.id] = item
        self.list.blockSignals(False)
        self.flags = {}
        self._todo = [s.id for s in shown]
        self.title.setText(f"Snapshots ({len(shown)})")
        self._fill_some()
        if keep != set(self.selected_ids()):
            self._on_selection()

    @property
    def is_filled(self) -> bool:
        """Whether every item shows its flags, tooltip and thumbnail (from the photo)."""
        return not self._todo and not self._icons and not self._thumbs.pending

    def _fill_some(self) -> None:
        """Fill in the next ``CHUNK`` items; the rest in the next event-loop turn."""
        if not self._todo:
            return
        batch, self._todo = self._todo[:CHUNK], self._todo[CHUNK:]
        shown = self._shown()
        for sid in batch:
            self._fill(sid, shown)
        if self._todo:
            QTimer.singleShot(0, self, self._fill_some)
        else:
            self.filled.emit()

    def _fill(self, snapshot_id: str, shown: list[Snapshot]) -> None:
        """One item's text, flags, tooltip, thumbnail and colour, from the project."""
        project, item = self.session.project, self._items.get(snapshot_id)
        snapshot = project.snapshots.get(snapshot_id)
        if item is None or snapshot is None:
            return
        flags = self.flag_memo.flags_of(snapshot, self._photo_shape(snapshot.view), shown)
        self.flags[snapshot_id] = flags
        unsure = is_uncertain(project, snapshot.id)
        item.setText(self._text(snapshot, flags, unsure))
        self._set_icon(item, snapshot_id)
        facing = snapshot_heading(project, snapshot.id)
        warning = "".join(f"\n⚠ {FLAG_TEXT[f]}" for f in flags)
        if unsure:
            warning += f"\n⇄? {UNSURE_TEXT} (Edit > Review facing)"
        rect = snapshot.cut_rect
        item.setToolTip(
            f"{snapshot.id}: {snapshot.bbox[2]}x{snapshot.bbox[3]} px at {snapshot.bbox[:2]}"
            + (f", cut from a {rect[2]}x{rect[3]} px rectangle" if rect else "")
            + (f"; facing: {facing} (H: it faces the other way)" if facing else "")
            + warning
        )
        if snapshot.excluded:
            item.setForeground(QColor(130, 130, 130))
        else:
            item.setData(Qt.ItemDataRole.ForegroundRole, None)

    def _set_icon(self, item: QListWidgetItem, snapshot_id: str) -> None:
        pixmap = self._thumbs.get(self.session.project, snapshot_id)
        icon = QIcon(pixmap)
        icon.addPixmap(pixmap, QIcon.Mode.Selected)
        item.setIcon(icon)

    def _on_photo(self) -> None:
        """A thumbnail photo arrived: the silhouettes given out become thumbnails,
        ``CHUNK`` per event-loop turn."""
        waiting = [sid for sid in self._items if not self._thumbs.is_final(sid)]
        self._icons = [sid for sid in waiting if sid not in self._todo]
        self._set_some_icons()

    def _set_some_icons(self) -> None:
        batch, self._icons = self._icons[:CHUNK], self._icons[CHUNK:]
        for sid in batch:
            if sid in self._items:
                self._set_icon(self._items[sid], sid)
        if self._icons:
            QTimer.singleShot(0, self, self._set_some_icons)

    @staticmethod
    def _text(snapshot: object, cut: tuple[str, ...] = (), unsure: bool = False) -> str:
        name = snapshot.name or snapshot.id  # type: ignore[attr-defined]
        flags = [
            f for f, on in (("flipped", snapshot.flipped), ("excluded", snapshot.excluded)) if on
        ]  # type: ignore[attr-defined]
        badge = f" ⚠ {', '.join(cut)}" if cut else ""
        badge += " ⇄?" if unsure else ""
        return name + badge + (f"\n({', '.join(flags)})" if flags else "")

    def _on_changed(self, field: str, key: str) -> None:
        if field == "views":
            self.refresh()
        elif field == "snapshots":
            self._update(key)

    def _update(self, snapshot_id: str) -> None:
        """One snapshot added, changed or deleted: that item, and the flags of the others
        that changed with it (the herd's fill), not the whole list."""
        snapshot = self.session.project.snapshots.get(snapshot_id)
        ours = snapshot is not None and snapshot.view == self.view_id
        item = self._items.get(snapshot_id)
        if item is None and not ours:
            return
        before = set(self.selected_ids())
        shown = self._shown()
        self.list.blockSignals(True)
        if not ours:
            self.list.takeItem(self.list.row(item))
            del self._items[snapshot_id]
            self.flags.pop(snapshot_id, None)
            self.flag_memo.forget(self.session.project.snapshots)
        elif item is None:
            item = QListWidgetItem(self._text(snapshot))
            item.setData(ID_ROLE, snapshot_id)
            self.list.insertItem([s.id for s in shown].index(snapshot_id), item)
            self._items[snapshot_id] = item
        if ours and snapshot_id not in self._todo:
            self._fill(snapshot_id, shown)
        self._refill_changed_flags(shown, snapshot_id)
        self.list.blockSignals(False)
        self.title.setText(f"Snapshots ({len(shown)})")
        if before != set(self.selected_ids()):
            self._on_selection()

    def _refill_changed_flags(self, shown: list[Snapshot], changed: str) -> None:
        """Refill the filled items whose flags an edit of ``changed`` changed."""
        if not shown:
            return
        now = self.flag_memo.flags(shown, self._photo_shape(shown[0].view))
        for sid, flags in now.items():
            if sid != changed and sid in self.flags and self.flags[sid] != flags:
                self._fill(sid, shown)

    def _on_selection(self) -> None:
        ids = self.selected_ids()
        self.selected.emit(ids[0] if ids else "")
        self.selection.emit(ids)

    # -- verbs -----------------------------------------------------------------------

    def edit_selected(self) -> None:
        ids = self.selected_ids()
        if ids:
            self.edit_requested.emit(ids[0])

    def rename_selected(self) -> None:
        ids = self.selected_ids()
        if not ids:
            return
        snapshot = self.session.project.snapshots[ids[0]]
        name, ok = QInputDialog.getText(
            self, "Rename snapshot", "Name:", text=snapshot.name or snapshot.id
        )
        if ok:
            edits.rename_snapshot(self.session, snapshot.id, name)
            self.message.emit(f"Renamed {snapshot.id} to {name.strip() or snapshot.id}.")

    def toggle_selected(self, flag: str) -> None:
        ids = self.selected_ids()
        if ids:
            value = not getattr(self.session.project.snapshots[ids[0]], flag)
            edits.set_flag(self.session, ids, flag, value)
            self.message.emit(f"{self.session.undo_stack.undoText()}.")

    def fix_facing_selected(self) -> None:
        """H: the selected animals face the other way from how their skeleton shows it."""
        for sid in self.selected_ids():
            self.message.emit(toggle_facing(self.session, sid))

    def confirm_delete(self, count: int) -> bool:
        """Ask before deleting several snapshots (a single one is one Ctrl+Z away)."""
        answer = QMessageBox.question(
            self,
            "Delete snapshots",
            f"Delete {count} snapshots? (Ctrl+Z brings them back.)",
            QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.Cancel,
            QMessageBox.StandardButton.Cancel,
        )
        return answer == QMessageBox.StandardButton.Yes

    def delete_selected(self) -> None:
        ids = self.selected_ids()
        if not ids or (len(ids) > 1 and not self.confirm_delete(len(ids))):
            return
        edits.delete_snapshots(self.session, ids)
        names = ", ".join(ids) if len(ids) <= 3 else f"{len(ids)} snapshots"
        self.message.emit(f"Deleted {names} (Ctrl+Z to undo).")

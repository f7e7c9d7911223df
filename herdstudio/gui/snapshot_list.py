"""The snapshot list of the cut panel: thumbnails of one view's cut-outs and their verbs.

Select, rename (F2 or double-click the name), exclude from the ordering, flip to the
herd's heading, delete, and edit again (Enter or double-click). Every verb is one
undoable step through ``herdstudio.gui.edits``.
"""

from __future__ import annotations

from PySide6.QtCore import QSize, Qt, Signal
from PySide6.QtGui import QAction, QColor, QIcon, QKeySequence
from PySide6.QtWidgets import (
    QAbstractItemView,
    QHBoxLayout,
    QInputDialog,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from herdstudio.core.pose.heading import snapshot_heading
from herdstudio.gui import edits
from herdstudio.gui.panels.thumbnails import Thumbnails
from herdstudio.gui.session import Session

THUMB = 72
ID_ROLE = Qt.ItemDataRole.UserRole


class SnapshotList(QWidget):
    """Thumbnails of the snapshots of one view, with select/rename/exclude/flip/delete.

    Signals: ``selected(snapshot_id)`` ("" when nothing is selected),
    ``edit_requested(snapshot_id)``.
    """

    selected = Signal(str)
    edit_requested = Signal(str)

    def __init__(self, session: Session, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.session = session
        self.view_id: str | None = None
        self._thumbs = Thumbnails(THUMB)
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
            ("flip", "Flip", "H", lambda: self.toggle_selected("flipped")),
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
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.title)
        layout.addWidget(self.list, 1)
        layout.addLayout(buttons)
        session.changed.connect(self._on_changed)
        session.project_replaced.connect(self.refresh)

    def set_view(self, view_id: str | None) -> None:
        """Show the snapshots of ``view_id``."""
        self.view_id = view_id
        self.refresh()

    def selected_ids(self) -> list[str]:
        return [item.data(ID_ROLE) for item in self.list.selectedItems()]

    def select(self, snapshot_id: str) -> None:
        """Select one snapshot (and scroll to it)."""
        for row in range(self.list.count()):
            item = self.list.item(row)
            if item.data(ID_ROLE) == snapshot_id:
                self.list.setCurrentItem(item)
                self.list.scrollToItem(item)
                return

    def refresh(self) -> None:
        """Rebuild the items from the project, keeping the selection."""
        keep = set(self.selected_ids())
        project = self.session.project
        self.list.blockSignals(True)
        self.list.clear()
        shown = project.snapshots_of(self.view_id) if self.view_id in project.views else []
        for snapshot in shown:
            icon = QIcon(self._thumbs.get(project, snapshot.id))
            icon.addPixmap(self._thumbs.get(project, snapshot.id), QIcon.Mode.Selected)
            item = QListWidgetItem(icon, self._text(snapshot))
            item.setData(ID_ROLE, snapshot.id)
            facing = snapshot_heading(project, snapshot.id)
            item.setToolTip(
                f"{snapshot.id}: {snapshot.bbox[2]}x{snapshot.bbox[3]} px at {snapshot.bbox[:2]}"
                + (f"; faces {facing} (H flips it)" if facing else "")
            )
            if snapshot.excluded:
                item.setForeground(QColor(130, 130, 130))
            self.list.addItem(item)
            item.setSelected(snapshot.id in keep)
        self.list.blockSignals(False)
        self.title.setText(f"Snapshots ({len(shown)})")
        if keep != set(self.selected_ids()):
            self._on_selection()

    @staticmethod
    def _text(snapshot: object) -> str:
        name = snapshot.name or snapshot.id  # type: ignore[attr-defined]
        flags = [
            f for f, on in (("flipped", snapshot.flipped), ("excluded", snapshot.excluded)) if on
        ]  # type: ignore[attr-defined]
        return name + (f"\n({', '.join(flags)})" if flags else "")

    def _on_changed(self, field: str, key: str) -> None:
        if field in ("snapshots", "views"):
            self.refresh()

    def _on_selection(self) -> None:
        ids = self.selected_ids()
        self.selected.emit(ids[0] if ids else "")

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

    def toggle_selected(self, flag: str) -> None:
        ids = self.selected_ids()
        if ids:
            value = not getattr(self.session.project.snapshots[ids[0]], flag)
            edits.set_flag(self.session, ids, flag, value)

    def delete_selected(self) -> None:
        ids = self.selected_ids()
        if ids:
            edits.delete_snapshots(self.session, ids)

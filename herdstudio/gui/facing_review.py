"""Review facing: every snapshot as in the photo with its skeleton's head marked; H fixes one.

``toggle_facing`` is the one verb (also the snapshot list's H): the snapshot's facing as
the skeleton shows it is turned round and recorded as the user's (``heading.set_facing``:
kept when the estimate is refreshed, confidence 1), and the snapshot is mirrored, or not,
to face the herd; one undoable edit. Without an estimate it only toggles the mirror.
"""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np
from PySide6.QtCore import QSize, Qt
from PySide6.QtGui import QAction, QIcon, QKeySequence
from PySide6.QtWidgets import (
    QAbstractItemView,
    QDialog,
    QDialogButtonBox,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from herdstudio.core.errors import HerdstudioError
from herdstudio.core.pose import heading
from herdstudio.core.pose.facing_text import (
    facing_words,
    head_point,
    is_uncertain,
    photo_facing,
)
from herdstudio.gui import edits
from herdstudio.gui.imaging import to_qpixmap
from herdstudio.gui.panels.thumbnails import snapshot_rgba
from herdstudio.gui.session import Session

SIDE = 120
ID_ROLE = Qt.ItemDataRole.UserRole
HEAD_RGB = (255, 40, 40)


def toggle_facing(session: Session, snapshot_id: str) -> str:
    """Turn the snapshot's facing round (as its skeleton shows it); the message to show."""
    project = session.project
    snapshot = project.snapshots[snapshot_id]
    estimate = project.headings.get(snapshot.view)
    if estimate is None or snapshot_id not in estimate.snapshots:
        edits.set_flag(session, [snapshot_id], "flipped", not snapshot.flipped)
        return f"{session.undo_stack.undoText()} (no facing estimate yet: order the view first)."
    facing = "left" if photo_facing(project, snapshot_id) == "right" else "right"
    new_heading, new_snapshot = heading.set_facing(project, snapshot_id, facing)
    changes = [("headings", snapshot.view, new_heading)]
    if new_snapshot.flipped != snapshot.flipped:
        changes.append(("snapshots", snapshot_id, new_snapshot))
    session.edit(f"Set the facing of {snapshot_id} to {facing}", changes)
    herd = new_heading.facing
    how = (
        f"mirrored to face the herd ({herd})" if new_snapshot.flipped else f"the herd faces {herd}"
    )
    return f"{snapshot_id} faces {facing} in the photo (set by hand; {how}). Ctrl+Z undoes it."


def review_image(session: Session, snapshot_id: str, side: int = SIDE) -> np.ndarray:
    """The snapshot as cut from the photo (never mirrored), on gray, its skeleton's head
    marked with a red dot and the way the skeleton faces with a red tick."""
    project = session.project
    snapshot = project.snapshots[snapshot_id]
    rgba = snapshot_rgba(project, replace(snapshot, flipped=False))
    alpha = rgba[..., 3:4].astype(np.float32) / 255
    rgb = (rgba[..., :3] * alpha + 60 * (1 - alpha)).astype(np.uint8)
    scale = side / max(rgb.shape[:2])
    size = (max(1, round(rgb.shape[1] * scale)), max(1, round(rgb.shape[0] * scale)))
    rgb = np.ascontiguousarray(cv2.resize(rgb, size, interpolation=cv2.INTER_AREA))
    try:
        x, y = head_point(project, snapshot_id)
    except HerdstudioError:
        return rgb
    centre = (round(x * scale), round(y * scale))
    cv2.circle(rgb, centre, max(3, side // 24), HEAD_RGB, -1, cv2.LINE_AA)
    tick = 1 if photo_facing(project, snapshot_id) == "right" else -1
    end = (centre[0] + tick * side // 8, centre[1])
    cv2.line(rgb, centre, end, HEAD_RGB, 2, cv2.LINE_AA)
    return rgb


class FacingReview(QDialog):
    """Each snapshot with a facing estimate, those to check first; H fixes the selected."""

    def __init__(self, session: Session, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.session = session
        self.setWindowTitle("Review facing")
        self.summary = QLabel()
        self.summary.setWordWrap(True)
        self.list = QListWidget()
        self.list.setViewMode(QListWidget.ViewMode.IconMode)
        self.list.setIconSize(QSize(SIDE, SIDE))
        self.list.setResizeMode(QListWidget.ResizeMode.Adjust)
        self.list.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.list.setMovement(QListWidget.Movement.Static)
        self.status = QLabel()
        self.fix_action = QAction("Fix facing (H)", self)
        self.fix_action.setShortcut(QKeySequence("H"))
        self.fix_action.setShortcutContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
        self.fix_action.triggered.connect(self.fix_selected)
        self.list.addAction(self.fix_action)
        fix = QPushButton("Fix facing (H)")
        fix.clicked.connect(self.fix_selected)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        buttons.rejected.connect(self.reject)
        buttons.addButton(fix, QDialogButtonBox.ButtonRole.ActionRole)
        layout = QVBoxLayout(self)
        for widget in (self.summary, self.list, self.status, buttons):
            layout.addWidget(widget)
        self.resize(760, 560)
        session.changed.connect(self._on_changed)
        self.refresh()

    def ids(self) -> list[str]:
        """The snapshots shown, in order (to check first)."""
        return [self.list.item(i).data(ID_ROLE) for i in range(self.list.count())]

    def refresh(self) -> None:
        """Rebuild the items from the project, keeping the selection."""
        keep = {item.data(ID_ROLE) for item in self.list.selectedItems()}
        project = self.session.project
        shown = [
            sid
            for h in project.headings.values()
            for sid in h.snapshots
            if sid in project.snapshots
        ]
        shown.sort(key=lambda sid: not is_uncertain(project, sid))
        self.list.clear()
        for sid in shown:
            item = QListWidgetItem(QIcon(to_qpixmap(review_image(self.session, sid))), "")
            item.setText(self._caption(sid))
            item.setData(ID_ROLE, sid)
            self.list.addItem(item)
            item.setSelected(sid in keep)
        self.summary.setText(self._summary(len(shown)))

    def _caption(self, sid: str) -> str:
        project = self.session.project
        estimate = project.headings[project.snapshots[sid].view]
        text = f"{sid}: {facing_words(project, sid)}"
        if sid in estimate.manual:
            return text + " (by hand)"
        badge = " ⚠" if is_uncertain(project, sid) else ""
        return f"{text} {estimate.confidence.get(sid, 0.0):.2f}{badge}"

    def _summary(self, count: int) -> str:
        herds = [
            f"view {v}: the herd faces {h.facing}"
            + ("" if h.herd_confidence is None else f" (confidence {h.herd_confidence:.2f})")
            for v, h in self.session.project.headings.items()
        ]
        if not count:
            return "No facing estimate yet: order a view first (the heading step makes one)."
        return (
            "; ".join(herds) + ". The red dot is the skeleton's head: where it sits on the "
            "rump, select the animal and press H. ⚠ marks those to check."
        )

    def fix_selected(self) -> None:
        ids = [item.data(ID_ROLE) for item in self.list.selectedItems()]
        for sid in ids:
            self.status.setText(toggle_facing(self.session, sid))

    def _on_changed(self, field: str, key: str) -> None:
        if field in ("headings", "snapshots", "fits", "views"):
            self.refresh()

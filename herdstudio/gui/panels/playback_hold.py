"""The hold of the shown frame (Aseprite's frame duration), edited through ``Session``.

The playback controls' Hold box shows how many frame steps the frame on screen stays
(``project.holds``, 1 unless held) and its milliseconds at the speed played; setting it
is one undoable edit of ``holds`` (a run of changes to one frame's hold is one step).
It edits while paused only: playing, the frame under it changes every few ticks.
"""

from __future__ import annotations

from PySide6.QtCore import QObject, QSignalBlocker

from herdstudio.core.animate.playback import FrameRef, Playback, ViewFrame
from herdstudio.core.project.holds import DEFAULT_HOLD
from herdstudio.gui.panels.playback_controls import PlaybackControls
from herdstudio.gui.session import DELETE, Session


class HoldEditor(QObject):
    """Ties the Hold box to the frame shown of the chosen view and to ``Session`` edits."""

    def __init__(self, session: Session, controls: PlaybackControls) -> None:
        super().__init__(controls)
        self.session = session
        self.controls = controls
        self.frame: ViewFrame | None = None
        self._merge_id = session.merge_id()
        controls.hold.valueChanged.connect(self._edited)

    @property
    def view(self) -> str:
        """The view whose shown frame the Hold box sets."""
        return self.controls.hold_view.currentText()

    def set_views(self, views: tuple[str, ...]) -> None:
        """Offer these views (the chooser shows with two or more), keeping the choice."""
        box = self.controls.hold_view
        chosen = box.currentText()
        with QSignalBlocker(box):
            box.clear()
            box.addItems(list(views))
            box.setCurrentIndex(max(0, box.findText(chosen)))
        box.setVisible(len(views) > 1)

    def show(self, playback: Playback | None, ref: FrameRef | None, playing: bool) -> None:
        """Show the hold of the frame on screen (and its ms); editable while paused."""
        hold_box = self.controls.hold
        self.frame = ref.views.get(self.view) if ref is not None else None
        hold_box.setEnabled(self.frame is not None and not playing)
        if self.frame is None or playback is None:
            self.controls.hold_ms.setText("")
            return
        hold = float(self.session.project.holds.get(self.frame.snapshot_id, DEFAULT_HOLD))
        if hold_box.value() != hold:
            with QSignalBlocker(hold_box):
                hold_box.setValue(hold)
        ms = 1000.0 * playback.period * hold / playback.length(self.view)
        self.controls.hold_ms.setText(f"{ms:.0f} ms")

    def _edited(self, value: float) -> None:
        """One undoable edit: the shown frame held ``value`` steps (1 removes the hold)."""
        if self.frame is None:
            return
        sid = self.frame.snapshot_id
        project = self.session.project
        value = round(float(value), 2)
        if value == float(project.holds.get(sid, DEFAULT_HOLD)) or sid not in project.snapshots:
            return
        snapshot = project.snapshots[sid]
        new = DELETE if value == DEFAULT_HOLD else value
        self.session.edit(
            f"Hold {snapshot.name or sid} ×{value:g}",
            [("holds", sid, new)],
            merge_id=self._merge_id,
        )

"""The cut panel's proposals on the photo: dashed boxes to click, Tab between, cut or dismiss.

``ProposalPicker`` watches the canvas: a left click on a dashed box (with the rectangle
tool; a press and release within ``CLICK_SLOP`` pixels, so a rectangle dragged from inside
a box is still a rectangle) cuts it, Tab and Shift+Tab move the focus between boxes (the
focused one is drawn bolder); the panel's Enter cuts the focused box and Delete dismisses
it. ``ProposalList`` is the review list beside the photo (CVAT's automatic annotation):
each box with its score, best first; Up/Down focus a box (drawn bolder on the photo),
Enter cuts it, Delete rejects it, "Reject all" clears the list.
"""

from __future__ import annotations

from typing import Any, Protocol, cast

from PySide6.QtCore import QEvent, QObject, QPointF, Qt, Signal
from PySide6.QtGui import QAction
from PySide6.QtWidgets import QHBoxLayout, QLabel, QListWidget, QPushButton, QVBoxLayout, QWidget

from herdstudio.gui.canvas import ImageCanvas
from herdstudio.gui.cut.controller import CutController
from herdstudio.gui.cut.overlays import CutOverlays
from herdstudio.gui.workers import JobRunner


class ProposalHost(Protocol):
    """What the proposals use of the cut panel (a protocol, so this module never imports
    the panel that holds it)."""

    canvas: ImageCanvas
    controller: CutController
    overlays: CutOverlays
    runner: JobRunner
    picker: ProposalPicker
    actions_by_name: dict[str, QAction]

    @property
    def tool_name(self) -> str: ...

    def cut_proposal(self, index: int) -> None: ...


CLICK_SLOP = 4
"""Screen pixels a click may move and still be a click."""


class ProposalPicker(QObject):
    """Mouse and Tab handling of the proposals of ``panel``; ``focused`` is an index."""

    def __init__(self, panel: ProposalHost) -> None:
        super().__init__(cast(QObject, panel))
        self.panel = panel
        self.focused = 0
        self._pressed: tuple[int, object] | None = None
        panel.controller.proposals_changed.connect(self.redraw)
        panel.canvas.viewport().installEventFilter(self)
        panel.canvas.installEventFilter(self)

    def redraw(self) -> None:
        """Show the controller's proposals, keeping the focus on a valid box."""
        proposals = self.panel.controller.proposals
        self.focused = min(self.focused, max(0, len(proposals) - 1))
        self.panel.overlays.show_proposals(proposals, self.focused)

    def at(self, point: QPointF) -> int:
        """The index of the proposal under a photo point, or -1."""
        for index, (x, y, w, h) in enumerate(self.panel.controller.proposals):
            if x <= point.x() < x + w and y <= point.y() < y + h:
                return index
        return -1

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt API
        """A click on a dashed proposal cuts it; Tab moves between proposals."""
        panel, proposals = self.panel, self.panel.controller.proposals
        kind = event.type()
        left = kind in (QEvent.Type.MouseButtonPress, QEvent.Type.MouseButtonRelease) and (
            event.button() == Qt.MouseButton.LeftButton  # type: ignore[attr-defined]
        )
        if proposals and left and panel.tool_name == "rect":
            position = event.position().toPoint()  # type: ignore[attr-defined]
            index = self.at(panel.canvas.mapToScene(position))
            if kind == QEvent.Type.MouseButtonPress:
                self._pressed = (index, position) if index >= 0 else None
            elif self._pressed is not None:
                start_index, start = self._pressed
                self._pressed = None
                moved = (position - start).manhattanLength()  # type: ignore[operator]
                if index == start_index and moved <= CLICK_SLOP:
                    panel.cut_proposal(index)
        tabs = (Qt.Key.Key_Tab, Qt.Key.Key_Backtab)
        if proposals and kind == QEvent.Type.KeyPress and event.key() in tabs:  # type: ignore[attr-defined]
            step = -1 if event.key() == Qt.Key.Key_Backtab else 1  # type: ignore[attr-defined]
            self.focused = (self.focused + step) % len(proposals)
            self.redraw()
            return True
        return super().eventFilter(watched, event)


class ProposalList(QWidget):
    """The proposals with their scores; ``focus_changed(index)`` as the user moves."""

    focus_changed = Signal(int)

    def __init__(self, panel: ProposalHost) -> None:
        super().__init__(cast(QWidget, panel))
        self.panel = panel
        self.scores: dict[tuple[int, int, int, int], float] = {}
        self.title = QLabel()
        self.title.setObjectName("sectionTitle")
        self.list = QListWidget()
        self.list.setToolTip("Up/Down: pick a box · Enter: cut it · Delete: reject it")
        self.list.installEventFilter(self)
        self.list.currentRowChanged.connect(self._on_row)
        self.accept_button = QPushButton("Cut")
        self.accept_button.setToolTip("Cut the chosen box (Enter)")
        self.accept_button.clicked.connect(self.accept_current)
        self.reject_button = QPushButton("Reject")
        self.reject_button.setToolTip("Reject the chosen box (Delete)")
        self.reject_button.clicked.connect(self.reject_current)
        self.accept_all_button = QPushButton("Cut all")
        self.accept_all_button.setToolTip(
            "Cut every proposed box together, one undo step (Cut all boxes)"
        )
        self.accept_all_button.clicked.connect(self.accept_all)
        self.reject_all_button = QPushButton("Reject all")
        self.reject_all_button.clicked.connect(self.reject_all)
        buttons = QHBoxLayout()
        buttons_in_order = (
            self.accept_button,
            self.accept_all_button,
            self.reject_button,
            self.reject_all_button,
        )
        for button in buttons_in_order:
            button.setAutoDefault(False)
            buttons.addWidget(button)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.title)
        layout.addWidget(self.list, 1)
        layout.addLayout(buttons)
        panel.runner.started.connect(self._on_job_started)
        panel.controller.proposals_changed.connect(self.refresh)
        self.refresh()

    def _on_job_started(self, name: str) -> None:
        """Listen to the proposal job's result for the boxes' scores."""
        job = self.panel.runner.jobs.get(name)
        if name == "propose" and job is not None:
            job.signals.done.connect(self._on_found)

    def _on_found(self, found: Any) -> None:
        self.scores = {tuple(p.bbox): float(p.score) for p in found}
        self.refresh()

    def refresh(self) -> None:
        """One row per proposal, in the picker's order, with its score."""
        boxes = self.panel.controller.proposals
        self.list.blockSignals(True)
        self.list.clear()
        for n, (x, y, w, h) in enumerate(boxes, 1):
            score = self.scores.get((x, y, w, h))
            shown = f"score {score:.2f}" if score is not None else "score –"
            self.list.addItem(f"{n}. {shown} · {w}×{h} at {x}, {y}")
        if boxes:
            self.list.setCurrentRow(min(self.panel.picker.focused, len(boxes) - 1))
        self.list.blockSignals(False)
        self.title.setText(f"Proposals ({len(boxes)})")
        self.setVisible(bool(boxes))

    def _on_row(self, row: int) -> None:
        if row >= 0:
            self.panel.picker.focused = row
            self.panel.picker.redraw()

    def accept_current(self) -> None:
        row = self.list.currentRow()
        if row >= 0:
            self.panel.cut_proposal(row)

    def reject_current(self) -> None:
        row = self.list.currentRow()
        if row >= 0:
            self.panel.controller.dismiss_proposal(row)

    def accept_all(self) -> None:
        """Cut every proposal together (the panel's *Cut all boxes*: one undo step)."""
        self.panel.actions_by_name["cut_all"].trigger()

    def reject_all(self) -> None:
        """Dismiss every proposal (none is proposed again in this session)."""
        while self.panel.controller.proposals:
            self.panel.controller.dismiss_proposal(0)

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt API
        """Enter cuts the chosen box, Delete rejects it (keyboard review)."""
        if watched is self.list and event.type() == QEvent.Type.KeyPress:
            key = event.key()  # type: ignore[attr-defined]
            if key in (Qt.Key.Key_Return, Qt.Key.Key_Enter):
                self.accept_current()
                return True
            if key in (Qt.Key.Key_Delete, Qt.Key.Key_Backspace):
                self.reject_current()
                return True
        return super().eventFilter(watched, event)

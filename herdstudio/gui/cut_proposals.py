"""The cut panel's proposals on the photo: dashed boxes to click, Tab between, cut or dismiss.

``ProposalPicker`` watches the canvas: a left click on a dashed box (with the rectangle
tool; a press and release within ``CLICK_SLOP`` pixels, so a rectangle dragged from inside
a box is still a rectangle) cuts it, Tab and Shift+Tab move the focus between boxes (the
focused one is drawn bolder); the panel's Enter cuts the focused box and Delete dismisses
it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from PySide6.QtCore import QEvent, QObject, QPointF, Qt

if TYPE_CHECKING:
    from herdstudio.gui.panels.cut_panel import CutPanel

CLICK_SLOP = 4
"""Screen pixels a click may move and still be a click."""


class ProposalPicker(QObject):
    """Mouse and Tab handling of the proposals of ``panel``; ``focused`` is an index."""

    def __init__(self, panel: CutPanel) -> None:
        super().__init__(panel)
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

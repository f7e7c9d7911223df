"""Refresh a panel from the project only while it is on screen; a hidden one catches up when shown.

Every session edit fires ``changed``; a hidden tab that rebuilt its graph, strips and
thumbnails on each one made Accept, undo and redo freeze the window (issue 13). A panel
asks ``DeferredRefresh.request`` instead: visible, it refreshes at once (so what the user
sees is never behind); hidden, it only remembers, and refreshes once when next shown.
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QEvent, QObject
from PySide6.QtWidgets import QWidget


class DeferredRefresh(QObject):
    """Calls ``refresh(full)`` now if ``widget`` is visible, else once on its next show."""

    def __init__(self, widget: QWidget, refresh: Callable[[bool], None]) -> None:
        super().__init__(widget)
        self._widget = widget
        self._refresh = refresh
        self._pending: bool | None = None  # None: nothing pending; True: a full refresh
        widget.installEventFilter(self)

    @property
    def pending(self) -> bool:
        """Whether a refresh waits for the widget to be shown."""
        return self._pending is not None

    def request(self, full: bool = False) -> None:
        """Refresh now (visible) or when shown; ``full`` also re-reads the views."""
        if self._widget.isVisible():
            self._refresh(full)
        else:
            self._pending = bool(self._pending) or full

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt's name
        if watched is self._widget and event.type() == QEvent.Type.Show and self.pending:
            full, self._pending = bool(self._pending), None
            self._refresh(full)
        return False

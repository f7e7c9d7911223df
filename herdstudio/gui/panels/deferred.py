"""Refresh a panel from the project only while it is on screen; a hidden one catches up when shown.

Every session edit fires ``changed``; a hidden tab that rebuilt its graph, strips and
thumbnails on each one made Accept, undo and redo freeze the window (issue 13). A panel
asks ``DeferredRefresh.request`` instead: visible, it refreshes at once (so what the user
sees is never behind); hidden, it only remembers, and refreshes once when next shown.
With ``coalesce``, a visible panel refreshes once at the next turn of the event loop for
all the requests of one edit (an edit of many keys fires ``changed`` for each).
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QEvent, QObject, QTimer
from PySide6.QtWidgets import QWidget


class DeferredRefresh(QObject):
    """Calls ``refresh(full)`` now if ``widget`` is visible, else once on its next show."""

    def __init__(
        self, widget: QWidget, refresh: Callable[[bool], None], *, coalesce: bool = False
    ) -> None:
        super().__init__(widget)
        self._widget = widget
        self._refresh = refresh
        self._coalesce = coalesce
        self._posted = False
        self._pending: bool | None = None  # None: nothing pending; True: a full refresh
        widget.installEventFilter(self)

    @property
    def pending(self) -> bool:
        """Whether a refresh waits for the widget to be shown (or, coalescing, posted)."""
        return self._pending is not None

    def request(self, full: bool = False) -> None:
        """Refresh now (visible) or when shown; ``full`` also re-reads the views."""
        self._pending = bool(self._pending) or full
        if not self._widget.isVisible():
            return
        if not self._coalesce:
            self._flush()
        elif not self._posted:
            self._posted = True
            QTimer.singleShot(0, self._posted_flush)

    def _posted_flush(self) -> None:
        self._posted = False
        if self._widget.isVisible():
            self._flush()

    def _flush(self) -> None:
        if self._pending is not None:
            full, self._pending = self._pending, None
            self._refresh(full)

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt's name
        if watched is self._widget and event.type() == QEvent.Type.Show:
            self._flush()
        return False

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

from herdstudio.gui.session import Session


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


class EditRefresh(QObject):
    """Asks ``deferred`` for one refresh per session edit that touches a ``watched`` field.

    An edit of many swaps (a recompute, Fit all) fires ``changed`` for each; the fields are
    noted and the refresh comes once the undo stack has moved (the edit is complete), or at
    the next turn of the event loop for a change made outside an undo step. A change of
    ``views`` asks for a full refresh.
    """

    def __init__(self, session: Session, deferred: DeferredRefresh, watched: tuple[str, ...]):
        super().__init__(deferred)
        self._deferred, self._watched = deferred, watched
        self._stale: str | None = None  # None, "view" or "full"
        session.changed.connect(self._on_changed)
        session.undo_stack.indexChanged.connect(self._flush)

    def _on_changed(self, field: str, _key: str) -> None:
        if field in self._watched:
            self._stale = "full" if field == "views" or self._stale == "full" else "view"
            QTimer.singleShot(0, self, self._flush)

    def _flush(self, *_: object) -> None:
        if self._stale is not None:
            full, self._stale = self._stale == "full", None
            self._deferred.request(full=full)

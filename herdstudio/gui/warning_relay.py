"""Warnings of the core (a mask in several pieces, say) shown in the status line.

The core warns with ``warnings.warn`` and a ``HerdstudioWarning``; the CLI prints it as one
line, and in the GUI it would go to stderr only. ``install``
hooks ``warnings.showwarning`` (chaining to the previous hook, so stderr still gets it)
and re-emits the core's warnings as ``relay.warned(text)``, from whatever thread warned:
a queued connection brings it to the window's status line.
"""

from __future__ import annotations

import warnings
from typing import Any

from PySide6.QtCore import QObject, Signal

from herdstudio.core.errors import HerdstudioWarning

SHOWN = (HerdstudioWarning,)
"""The warning categories the GUI shows."""


class WarningRelay(QObject):
    """``warned(text)``: a core warning's one-line message."""

    warned = Signal(str)


relay = WarningRelay()


def _hook(previous: Any) -> Any:
    def show(message: Any, category: type, filename: str, lineno: int, *args: Any) -> None:
        if issubclass(category, SHOWN):
            relay.warned.emit(str(message).splitlines()[0])
        previous(message, category, filename, lineno, *args)

    show.herdstudio_relay = True  # type: ignore[attr-defined]
    return show


def install() -> WarningRelay:
    """Hook the core's warnings (once; again if something restored the hook since)."""
    if not getattr(warnings.showwarning, "herdstudio_relay", False):
        warnings.showwarning = _hook(warnings.showwarning)
    return relay

"""The in-progress cut ("draft") of the cut panel, and the model that shows it.

The draft — rectangle, GrabCut strokes, the proposal mask and the GrabCut state to refine
from — is not part of the project until Accept turns it into a snapshot. Still, every
state of it is undoable: each change goes through ``Session.edit_outside``, which swaps one
frozen ``Draft`` for another (undo is a swap of references, as for project edits). So
Ctrl+Z walks back through strokes, proposals and accepted snapshots in one history. A
background GrabCut result *completes* the step that started it (the step "Rectangle" or
"Stroke" and its proposal share a merge id), so one stroke stays one undo step.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from PySide6.QtCore import QObject, Signal

_tokens = itertools.count(1)

BBox = tuple[int, int, int, int]


@dataclass(frozen=True, eq=False)
class Draft:
    """One state of the cut being made in a view.

    ``mask`` covers ``bbox`` (as in ``Snapshot``); ``result`` is the last ``CutResult``
    (its GrabCut ``state`` lets a refine start where the last run stopped);
    ``snapshot_id`` is set when an accepted snapshot is being edited again;
    ``takes_back`` when its animal had been taken by earlier unlocked cuts (its refines
    may then take their pixels; Accept takes them back from those cuts).
    """

    view: str
    rect: BBox | None = None
    strokes: tuple[Any, ...] = ()
    mask: np.ndarray | None = None
    bbox: BBox | None = None
    result: Any = None
    snapshot_id: str | None = None
    pending: bool = False
    takes_back: bool = False
    token: int = field(default_factory=lambda: next(_tokens))

    def evolve(self, **changes: Any) -> Draft:
        """A new draft with ``changes`` and a fresh token (a new undo state)."""
        return replace(self, token=next(_tokens), **changes)

    @property
    def has_mask(self) -> bool:
        return self.mask is not None and bool(np.any(self.mask))


class DraftModel(QObject):
    """Holds the current ``Draft`` (or None); ``changed`` fires after every swap."""

    changed = Signal()

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.draft: Draft | None = None

    def show(self, draft: Draft | None) -> None:
        """Make ``draft`` the current one (the ``show`` of the session's draft edits)."""
        self.draft = draft
        self.changed.emit()

"""The in-progress cut ("draft") of the cut panel, and the undo command that swaps it.

The draft — rectangle, GrabCut strokes, the proposal mask and the GrabCut state to refine
from — is not part of the project until Accept turns it into a snapshot. Still, every
state of it is undoable: each change is a ``DraftEdit`` pushed onto the *session's* undo
stack, which swaps one frozen ``Draft`` for another (undo is a swap of references, as for
project edits). So Ctrl+Z walks back through strokes, proposals and accepted snapshots in
one history. A background GrabCut result *completes* the step that started it (the step
"Rectangle" or "Stroke" merges with its proposal), so one stroke stays one undo step.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoCommand

DRAFT_MERGE_ID = 0x6A_D0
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

    def swap(self, draft: Draft | None) -> Draft | None:
        """Set the draft and return the old one; used by ``DraftEdit`` only."""
        old, self.draft = self.draft, draft
        self.changed.emit()
        return old


class DraftEdit(QUndoCommand):
    """One undoable change of the draft; ``completes`` merges a job's result into its step."""

    def __init__(
        self, model: DraftModel, text: str, new: Draft | None, *, completes: Draft | None = None
    ) -> None:
        super().__init__(text)
        self._model = model
        self._new = new
        self._old: Draft | None = model.draft
        self._completes = completes

    def id(self) -> int:  # noqa: A003 - Qt's name
        return DRAFT_MERGE_ID

    def redo(self) -> None:
        self._old = self._model.swap(self._new)

    def undo(self) -> None:
        self._model.swap(self._old)

    def mergeWith(self, other: QUndoCommand) -> bool:  # noqa: N802 - Qt's name
        if not isinstance(other, DraftEdit) or other._completes is None:
            return False
        if other._completes is not self._new:
            return False
        self._new = other._new
        return True

"""The one mutation gateway of the GUI: the open project, its undo stack, change signals.

Panels read ``session.project`` and never assign into it. Every user edit goes through
``Session.edit``, which pushes one ``ProjectEdit`` onto the ``QUndoStack``: a list of
``(field, key, value)`` swaps of immutable values, so undo is a swap of references back.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoCommand, QUndoStack

from herdstudio.core.project.model import Project

DICT_FIELDS = ("views", "snapshots", "constraints", "distances", "cycles", "fits")
VALUE_FIELDS = ("parameters", "link")
DELETE = object()
"""As a change's value: remove the key (its position is restored on undo)."""

Change = tuple[str, str, Any]


class Session(QObject):
    """Owns the ``Project`` and the ``QUndoStack``; emits what changed.

    ``changed(field, key)`` fires after every swap (``key`` is ``""`` for the value
    fields ``parameters`` and ``link``); ``project_replaced`` after open/new.
    """

    changed = Signal(str, str)
    project_replaced = Signal()

    def __init__(self, project: Project | None = None, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.project = project if project is not None else Project()
        self.undo_stack = QUndoStack(self)
        self.undo_stack.setUndoLimit(200)

    def set_project(self, project: Project) -> None:
        """Replace the whole project (open, new); the undo history starts afresh."""
        self.project = project
        self.undo_stack.clear()
        self.undo_stack.setClean()
        self.project_replaced.emit()

    def edit(self, text: str, changes: Iterable[Change], *, merge_id: int = -1) -> None:
        """Apply ``changes`` as one undoable step labelled ``text``.

        A run of edits with the same ``merge_id`` (>= 0) on the same keys merges into
        one step, e.g. keyboard nudges of a joint.
        """
        changes = list(changes)
        if changes:
            self.undo_stack.push(ProjectEdit(self, text, changes, merge_id))

    def swap(self, field: str, key: str, value: Any, index: int | None = None) -> tuple[Any, int]:
        """Set one value and return ``(old value, old index)``; used by ``ProjectEdit`` only."""
        if field in VALUE_FIELDS:
            old = getattr(self.project, field)
            setattr(self.project, field, None if value is DELETE else value)
            self.changed.emit(field, "")
            return old, -1
        if field not in DICT_FIELDS:
            raise KeyError(f"unknown project field {field!r}")
        table: dict[str, Any] = getattr(self.project, field)
        keys = list(table)
        old_index = keys.index(key) if key in table else -1
        old = table.get(key, DELETE)
        if value is DELETE:
            table.pop(key, None)
        elif index is None or index < 0 or key in table:
            table[key] = value
        else:
            items = [(k, v) for k, v in table.items() if k != key]
            items.insert(min(index, len(items)), (key, value))
            table.clear()
            table.update(items)
        self.changed.emit(field, key)
        return old, old_index


class ProjectEdit(QUndoCommand):
    """One undoable step: swap values into the project, and back on undo."""

    def __init__(self, session: Session, text: str, changes: list[Change], merge_id: int):
        super().__init__(text)
        self._session = session
        self._new = changes
        self._old: list[tuple[str, str, Any, int]] = []
        self._merge_id = merge_id

    def id(self) -> int:  # noqa: A003 - Qt's name
        return self._merge_id

    def redo(self) -> None:
        self._old = []
        for field, key, value in self._new:
            old, index = self._session.swap(field, key, value)
            self._old.append((field, key, old, index))

    def undo(self) -> None:
        for field, key, old, index in reversed(self._old):
            self._session.swap(field, key, old, index)

    def mergeWith(self, other: QUndoCommand) -> bool:  # noqa: N802 - Qt's name
        if not isinstance(other, ProjectEdit) or other.id() != self.id():
            return False
        if [c[:2] for c in other._new] != [c[:2] for c in self._new]:
            return False
        self._new = other._new
        return True

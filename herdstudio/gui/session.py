"""The one mutation gateway of the GUI: the open project, its undo stack, change signals.

Panels read ``session.project`` and never assign into it. Every user edit goes through
``Session.edit``, which pushes one ``ProjectEdit`` onto the ``QUndoStack``. The edit
itself is the core's ``core.project.edit.Edit`` (a list of ``(field, key, value)`` swaps
of immutable values, so undo is a swap of references back); ``ProjectEdit`` only wraps
it for Qt and turns each swap into a ``changed`` signal.

Values kept outside the project but undone with it (the cut in progress, the template
being edited) go through ``Session.edit_outside``: one frozen value swapped for another.
This module is the only one that makes undo commands; merge ids come from ``merge_id``.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import Any

from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoCommand, QUndoStack

from herdstudio.core.project.edit import DELETE, Change, Edit
from herdstudio.core.project.model import Project

__all__ = ["DELETE", "Change", "OutsideEdit", "ProjectEdit", "Session"]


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
        self._merge_ids = itertools.count()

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
            self.undo_stack.push(ProjectEdit(self, Edit(text, changes, merge_id)))

    def edit_outside(
        self,
        text: str,
        show: Callable[[Any], None],
        before: Any,
        after: Any,
        *,
        merge_id: int = -1,
    ) -> None:
        """Swap a frozen value kept outside the project as one undoable step ``text``:
        ``show(after)`` now and on redo, ``show(before)`` on undo.

        A step with the same ``merge_id`` (>= 0) and ``show`` that starts from this one's
        ``after`` merges into it (a GrabCut stroke and the proposal that completes it).
        """
        self.undo_stack.push(OutsideEdit(text, show, before, after, merge_id))

    def merge_id(self) -> int:
        """A merge id no other edit of this session uses: the edits given it merge into one
        undo step (a run of nudges of one control, a hand edit and the scoring that ends it)."""
        return next(self._merge_ids)

    @contextmanager
    def macro(self, text: str) -> Iterator[None]:
        """Group the edits made inside the ``with`` block into one undo step ``text``."""
        self.undo_stack.beginMacro(text)
        try:
            yield
        finally:
            self.undo_stack.endMacro()


class ProjectEdit(QUndoCommand):
    """The ``QUndoCommand`` of one core ``Edit``: redo applies it, undo reverts it."""

    def __init__(self, session: Session, edit: Edit) -> None:
        super().__init__(edit.text)
        self.session = session
        self.edit = edit

    def id(self) -> int:  # noqa: A003 - Qt's name
        return self.edit.merge_id

    def redo(self) -> None:
        self.edit.apply(self.session.project, self.session.changed.emit)

    def undo(self) -> None:
        self.edit.revert(self.session.project, self.session.changed.emit)

    def mergeWith(self, other: QUndoCommand) -> bool:  # noqa: N802 - Qt's name
        return isinstance(other, ProjectEdit) and self.edit.merge(other.edit)


class OutsideEdit(QUndoCommand):
    """The ``QUndoCommand`` of ``Session.edit_outside``: show one value or the other."""

    def __init__(
        self, text: str, show: Callable[[Any], None], before: Any, after: Any, merge_id: int
    ) -> None:
        super().__init__(text)
        self.show, self.before, self.after, self.merge_id = show, before, after, merge_id

    def id(self) -> int:  # noqa: A003 - Qt's name
        return self.merge_id

    def redo(self) -> None:
        self.show(self.after)

    def undo(self) -> None:
        self.show(self.before)

    def mergeWith(self, other: QUndoCommand) -> bool:  # noqa: N802 - Qt's name
        if not isinstance(other, OutsideEdit) or self.merge_id < 0:
            return False
        if other.merge_id != self.merge_id or other.show != self.show:
            return False
        if other.before is not self.after:
            return False
        self.after = other.after
        return True

"""Undoable edits of a project, without Qt: swaps of immutable values in and out.

Every value inside a ``Project`` is frozen, so an edit is a list of ``(field, key, value)``
changes, and applying it swaps the new values in while keeping the old ones; reverting
swaps them back (a removed key goes back to its old position). The GUI's undo stack only
wraps an ``Edit`` (``gui/session.py``); the rules live here and are tested without Qt.

>>> from herdstudio.core.project.model import OrderingConstraints
>>> project = Project()
>>> pin = Edit("Pin", [("constraints", "side", OrderingConstraints(pinned=("a", "b")))])
>>> pin.apply(project)
>>> project.constraints["side"].pinned
('a', 'b')
>>> pin.revert(project)
>>> project.constraints
{}
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from herdstudio.core.project.model import TABLE_FIELDS, VALUE_FIELDS, Project


class _Delete:
    """The ``DELETE`` sentinel's type (one instance; its repr reads well in tracebacks)."""

    def __repr__(self) -> str:
        return "DELETE"


DELETE: Any = _Delete()
"""As a change's value: remove the key (its position is restored on revert)."""

Change = tuple[str, str, Any]
"""``(field, key, value)``: ``key`` is ``""`` for the value fields (``parameters``, ``link``)."""

Changed = Callable[[str, str], None]
"""``changed(field, key)``, called after each swap."""


def swap(project: Project, field: str, key: str, value: Any, index: int = -1) -> tuple[Any, int]:
    """Put one value into ``project`` and return what was there, and where.

    Parameters
    ----------
    project : Project
        Changed in place.
    field : str
        One of ``model.TABLE_FIELDS`` (a dict keyed by id) or ``model.VALUE_FIELDS``.
    key : str
        The id inside a table field; ignored for a value field.
    value : object or DELETE
        The new frozen value; ``DELETE`` removes the key (a value field becomes None).
    index : int
        Where to insert ``key`` when it is new (its old position, when reverting a
        removal); -1 appends.

    Returns
    -------
    old : object or DELETE
        The previous value (``DELETE`` when the key was absent).
    old_index : int
        The key's previous position in its table, -1 when absent or a value field.

    Raises
    ------
    KeyError
        For a field that is not a table or value field of ``Project``.
    """
    if field in VALUE_FIELDS:
        old = getattr(project, field)
        setattr(project, field, None if value is DELETE else value)
        return old, -1
    if field not in TABLE_FIELDS:
        raise KeyError(f"unknown project field {field!r}")
    table: dict[str, Any] = getattr(project, field)
    old_index = list(table).index(key) if key in table else -1
    old = table.get(key, DELETE)
    if value is DELETE:
        table.pop(key, None)
    elif index < 0 or key in table:
        table[key] = value
    else:
        items = [(k, v) for k, v in table.items() if k != key]
        items.insert(min(index, len(items)), (key, value))
        table.clear()
        table.update(items)
    return old, old_index


@dataclass
class Edit:
    """One undoable step labelled ``text``: ``changes`` applied in order, reverted in reverse.

    Edits with the same ``merge_id`` (>= 0) on the same ``(field, key)`` list merge into one
    step, e.g. a run of keyboard nudges of a joint: ``merge`` keeps this edit's old values and
    takes the other's new ones, so one revert undoes them all.

    Attributes
    ----------
    text : str
        The step's name in the Edit menu and the status line.
    changes : list of (field, key, value)
        What to swap in (``value`` may be ``DELETE``); see ``swap``.
    merge_id : int
        -1 for a step of its own; a ``Session.merge_id()`` to merge a run of edits.
    """

    text: str
    changes: list[Change]
    merge_id: int = -1
    _old: list[tuple[str, str, Any, int]] = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        self.changes = list(self.changes)

    def apply(self, project: Project, changed: Changed | None = None) -> None:
        """Swap the new values in, remembering the old ones (again after a revert)."""
        self._old = []
        for name, key, value in self.changes:
            old, index = swap(project, name, key, value)
            self._old.append((name, key, old, index))
            if changed is not None:
                changed(name, key if name in TABLE_FIELDS else "")

    def revert(self, project: Project, changed: Changed | None = None) -> None:
        """Swap the old values back, last change first, each at its old position."""
        for name, key, old, index in reversed(self._old):
            swap(project, name, key, old, index)
            if changed is not None:
                changed(name, key if name in TABLE_FIELDS else "")

    def merge(self, other: Edit) -> bool:
        """Fold ``other`` (applied after this one) into this edit; False if it cannot."""
        if self.merge_id < 0 or other.merge_id != self.merge_id:
            return False
        if [c[:2] for c in other.changes] != [c[:2] for c in self.changes]:
            return False
        self.changes = list(other.changes)
        return True

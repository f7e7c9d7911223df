"""Common snapshot edits, each one undoable step through ``Session.edit``.

These are the verbs of the snapshot list and the cut panel (rename, exclude, flip,
delete, add, replace the mask); they build new frozen values and hand them to the
session, never mutating the project themselves.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace

import numpy as np

from herdstudio.core.cut.accept import new_snapshot
from herdstudio.core.project.model import Snapshot, ViewAxis
from herdstudio.gui.session import DELETE, Session

BBox = tuple[int, int, int, int]


def add_snapshot(
    session: Session,
    view_id: str,
    mask: np.ndarray,
    bbox: BBox,
    *,
    cut_rect: BBox | None = None,
    by_hand: bool = False,
) -> str:
    """Add a new snapshot of ``view_id`` (as ``herdstudio cut --project`` does); its id.

    ``cut_rect`` is the rectangle the animal was cut from (None: drawn by hand),
    ``by_hand`` whether it was corrected by hand (locked)."""
    snapshot = new_snapshot(
        session.project, view_id, mask, bbox, cut_rect=cut_rect, by_hand=by_hand
    )
    session.edit(f"Add snapshot {snapshot.id}", [("snapshots", snapshot.id, snapshot)])
    return snapshot.id


def replace_mask(
    session: Session,
    snapshot_id: str,
    mask: np.ndarray,
    bbox: BBox,
    *,
    cut_rect: BBox | None = None,
    by_hand: bool = False,
) -> None:
    """Give a snapshot a new cut (keeps its id, name and flags); ``cut_rect`` is the
    rectangle of the new cut (None: edited by hand only, the old rectangle is kept);
    ``by_hand`` marks it corrected by hand (once set, it stays)."""
    old = session.project.snapshots[snapshot_id]
    rect, hand = cut_rect or old.cut_rect, by_hand or old.by_hand
    new = replace(old, mask=mask, bbox=bbox, cut_rect=rect, by_hand=hand)
    session.edit(f"Re-cut {_label(old)}", [("snapshots", snapshot_id, new)])


def rename_snapshot(session: Session, snapshot_id: str, name: str) -> None:
    """Set a snapshot's display name (blank = show its id)."""
    old = session.project.snapshots[snapshot_id]
    name = name.strip()
    if name != old.name:
        session.edit(f"Rename {_label(old)}", [("snapshots", snapshot_id, replace(old, name=name))])


def set_flag(session: Session, snapshot_ids: Iterable[str], flag: str, value: bool) -> None:
    """Set ``excluded`` or ``flipped`` on several snapshots in one step."""
    if flag not in ("excluded", "flipped"):
        raise ValueError(f"unknown snapshot flag {flag!r}")
    snapshots = session.project.snapshots
    changes = [
        ("snapshots", sid, replace(snapshots[sid], **{flag: value}))
        for sid in snapshot_ids
        if sid in snapshots and getattr(snapshots[sid], flag) != value
    ]
    verb = {("excluded", True): "Exclude", ("excluded", False): "Include"}.get(
        (flag, value), "Flip" if value else "Unflip"
    )
    session.edit(f"{verb} {_count(changes)}", changes)


def delete_snapshots(session: Session, snapshot_ids: Iterable[str]) -> None:
    """Delete snapshots (and their fits and frame holds) in one step."""
    project = session.project
    ids = [sid for sid in snapshot_ids if sid in project.snapshots]
    changes = [("snapshots", sid, DELETE) for sid in ids]
    changes += [("fits", sid, DELETE) for sid in ids if sid in project.fits]
    changes += [("holds", sid, DELETE) for sid in ids if sid in project.holds]
    session.edit(f"Delete {_count(ids)}", changes)


def _label(snapshot: Snapshot) -> str:
    return snapshot.name or snapshot.id


def _count(items: list[object]) -> str:
    return "1 snapshot" if len(items) == 1 else f"{len(items)} snapshots"


def set_views(session: Session, axes: list[ViewAxis], templates: list[str]) -> None:
    """Set every view's axis and template (in project order) in one step."""
    changes = [
        ("views", view.id, replace(view, axis=axis, template=template))
        for view, axis, template in zip(
            session.project.views.values(), axes, templates, strict=True
        )
        if view.axis != axis or view.template != template
    ]
    session.edit("Set view axes and templates", changes)

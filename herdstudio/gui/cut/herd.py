"""The herd side of the cut panel's edits: which earlier cuts may give pixels back, and
the project edits of "Cut all boxes" and of an Accept that takes pixels back.

An earlier cut is *unlocked* (may give back pixels a new animal claims) when it was cut
from a rectangle (``Snapshot.cut_rect``) and not corrected by hand (``Snapshot.by_hand``,
saved in the project: accepted with brush, eraser, lasso or polygon edits); masks from
files, drawn by hand or corrected by hand are locked and never change without a stroke of
the user (``accept.is_unlocked``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from herdstudio.core.cut.accept import is_unlocked
from herdstudio.core.cut.cleanup import crop_to_mask
from herdstudio.core.cut.together import boxes_overlap
from herdstudio.core.project.model import Project, Snapshot
from herdstudio.gui.cut.draft import BBox
from herdstudio.gui.edits import add_snapshot, replace_mask
from herdstudio.gui.session import Session


def on_frame(mask: np.ndarray, bbox: BBox, frame: BBox) -> np.ndarray:
    """``mask`` (covering ``bbox``) on a False canvas covering ``frame``, clipped."""
    out = np.zeros((frame[3], frame[2]), bool)
    x0, y0 = max(bbox[0], frame[0]), max(bbox[1], frame[1])
    x1 = min(bbox[0] + bbox[2], frame[0] + frame[2])
    y1 = min(bbox[1] + bbox[3], frame[1] + frame[3])
    if x1 > x0 and y1 > y0:
        part = mask[y0 - bbox[1] : y1 - bbox[1], x0 - bbox[0] : x1 - bbox[0]]
        out[y0 - frame[1] : y1 - frame[1], x0 - frame[0] : x1 - frame[0]] = part
    return out


def herd(project: Project, view_id: str, exclude: str | None) -> list[Snapshot]:
    """The view's accepted cut-outs with pixels (``accept.members_of``'s order)."""
    return [s for s in project.snapshots_of(view_id) if s.id != exclude and s.mask.any()]


def free_indices(project: Project, view_id: str, exclude: str | None) -> list[int]:
    """Indices in ``herd`` of the unlocked cuts (module docstring)."""
    return [i for i, s in enumerate(herd(project, view_id, exclude)) if is_unlocked(s)]


def without_locked(
    project: Project,
    view_id: str,
    exclude: str | None,
    mask: np.ndarray,
    bbox: BBox,
) -> tuple[np.ndarray, BBox]:
    """``mask`` without the pixels of the view's locked cuts."""
    free = set(free_indices(project, view_id, exclude))
    out = np.asarray(mask, bool).copy()
    for i, s in enumerate(herd(project, view_id, exclude)):
        if i not in free:
            out &= ~on_frame(s.mask, s.bbox, bbox)
    if not out.any():
        return out, bbox
    return crop_to_mask(out, offset=bbox[:2])


def take_back(
    session: Session,
    view_id: str,
    new_id: str,
    cut: tuple[np.ndarray, BBox],
) -> str:
    """Unlocked cuts lose the pixels the accepted ``cut`` (mask, bbox) covers, never all
    of theirs; the names and pixel counts as words ('' if none)."""
    mask, bbox = cut
    free = set(free_indices(session.project, view_id, new_id))
    words = []
    for i, s in enumerate(herd(session.project, view_id, new_id)):
        if i not in free:
            continue
        lost = s.mask & on_frame(mask, bbox, s.bbox)
        if lost.any() and (s.mask & ~lost).any():
            kept, kept_box = crop_to_mask(s.mask & ~lost, offset=s.bbox[:2])
            replace_mask(session, s.id, kept, kept_box)
            words.append(f"{s.name or s.id} ({int(lost.sum())} px)")
    return ", ".join(words)


def apply_cut_all(
    session: Session,
    view_id: str,
    snapshots: Sequence[Snapshot],
    found: Sequence[tuple[BBox, Any]],
    joint: Any,
) -> None:
    """The edits of a joint cut: take-backs, then one snapshot per animal found."""
    for index, piece in joint.retaken.items():
        replace_mask(session, snapshots[index].id, piece.mask, piece.bbox)
    for rect, piece in found:
        add_snapshot(session, view_id, piece.mask, piece.bbox, cut_rect=rect)


def empty_words(project: Project, view_id: str, exclude: str | None, rect: BBox) -> str:
    """The status line of a cut that found nothing in ``rect``: which locked cuts hold
    pixels there (corrected by hand, or not cut from a rectangle), if any."""
    free = set(free_indices(project, view_id, exclude))
    locked = [
        s.name or s.id
        for i, s in enumerate(herd(project, view_id, exclude))
        if i not in free and on_frame(s.mask, s.bbox, rect).any()
    ]
    if not locked:
        return "No animal found in the rectangle: draw it around one animal, or add strokes."
    return (
        f"No animal found in the rectangle: its pixels belong to {', '.join(locked)}, locked "
        "(corrected by hand or not cut from a rectangle). Erase them there by hand, or "
        "paint this animal with the brush."
    )


def cut_all_words(
    snapshots: Sequence[Snapshot], boxes: Sequence[BBox], joint: Any, free: Sequence[int]
) -> str:
    """The status line after "Cut all boxes": how many animals, boxes without, take-backs,
    and the locked cuts (``free`` are the unlocked indices) over the boxes that held none."""
    gave = ", ".join(f"{snapshots[i].id} gave back {n} px" for i, n in joint.taken.items())
    empty = [b for b, p in zip(boxes, joint.animals, strict=True) if p is None]
    found = len(boxes) - len(empty)
    locked = [
        s.id
        for i, s in enumerate(snapshots)
        if i not in set(free) and any(boxes_overlap(s.bbox, b) for b in empty)
    ]
    return (
        f"{found} animal(s) cut together"
        + (f"; {len(empty)} box(es) held none" if empty else "")
        + (f"; {gave} (cut from a rectangle, not corrected by hand)" if gave else "")
        + (
            f"; {', '.join(locked)} locked (corrected by hand or not cut from a rectangle): "
            "erase there by hand to free the pixels"
            if locked
            else ""
        )
        + "."
    )

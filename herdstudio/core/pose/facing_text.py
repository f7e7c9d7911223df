"""A snapshot's facing as the user reads it: words, the uncertain badge, the JSON report,
and where the skeleton's head is (for the review).

Reads ``Project.headings`` (``heading.compute_heading``); nothing here estimates.
"""

from __future__ import annotations

import numpy as np

from herdstudio.core.pose.facing_cues import UNKNOWN
from herdstudio.core.pose.kinematics import forward_kinematics, skeleton_2d
from herdstudio.core.pose.outline import initial_placement
from herdstudio.core.pose.posing import skeleton_xy, view_template
from herdstudio.core.project.model import Project

LOW_CONFIDENCE = 0.65  # below this a snapshot's estimated facing is shown as uncertain


def facing_words(project: Project, snapshot_id: str) -> str:
    """A snapshot's facing in words: ``"left"``, ``"right"`` or ``"cannot tell"``.

    Parameters
    ----------
    project : Project
    snapshot_id : str

    Returns
    -------
    str
        "" when its view has no estimate for it.
    """
    heading = project.headings.get(project.snapshots[snapshot_id].view)
    if heading is None or snapshot_id not in heading.snapshots:
        return ""
    facing = heading.snapshots[snapshot_id]
    return "cannot tell" if facing == UNKNOWN else facing


def is_uncertain(project: Project, snapshot_id: str) -> bool:
    """Whether a snapshot's estimated facing is "cannot tell" or below ``LOW_CONFIDENCE``.

    A facing set by hand is never uncertain.

    Parameters
    ----------
    project : Project
    snapshot_id : str

    Returns
    -------
    bool
    """
    heading = project.headings.get(project.snapshots[snapshot_id].view)
    if heading is None or snapshot_id not in heading.snapshots:
        return False
    if snapshot_id in heading.manual:
        return False
    low = heading.confidence.get(snapshot_id, 0.0) < LOW_CONFIDENCE
    return heading.snapshots[snapshot_id] == UNKNOWN or low


def facing_report(project: Project, view_id: str) -> dict | None:
    """The view's facings for ``order --json``.

    Parameters
    ----------
    project : Project
    view_id : str

    Returns
    -------
    dict or None
        ``herd``, its ``confidence`` and ``snapshots``: per id its ``side``, ``confidence``
        and ``by_hand``; None when the view has no estimate.
    """
    heading = project.headings.get(view_id)
    if heading is None:
        return None
    return {
        "herd": heading.facing,
        "confidence": heading.herd_confidence,
        "snapshots": {
            sid: {
                "side": "cannot tell" if f == UNKNOWN else f,
                "confidence": heading.confidence.get(sid),
                "by_hand": sid in heading.manual,
            }
            for sid, f in heading.snapshots.items()
        },
    }


def facing_lines(project: Project, view_id: str) -> list[str]:
    """``info`` / ``order`` lines: the herd's confidence and the snapshots to check.

    Parameters
    ----------
    project : Project
    view_id : str

    Returns
    -------
    list of str
        Empty when the view has no estimate.
    """
    heading = project.headings.get(view_id)
    if heading is None:
        return []
    sure = (
        "not measured (estimated before confidences)"
        if heading.herd_confidence is None
        else f"{heading.herd_confidence:.2f}"
    )
    lines = [f"facing: the herd faces {heading.facing}, confidence {sure}"]
    uncertain = [sid for sid in heading.snapshots if is_uncertain(project, sid)]
    if uncertain:
        items = ", ".join(
            f"{sid} ({facing_words(project, sid)}, {heading.confidence.get(sid, 0.0):.2f})"
            for sid in uncertain
        )
        lines.append(f"facing to check (cannot tell or low confidence): {items}")
    if heading.manual:
        lines.append(f"facing set by hand: {', '.join(heading.manual)}")
    return lines


def photo_facing(project: Project, snapshot_id: str) -> str:
    """Which way the view's skeleton faces over this snapshot in the photo.

    Parameters
    ----------
    project : Project
    snapshot_id : str

    Returns
    -------
    {"left", "right"}
        The herd's facing ("right" without an estimate), mirrored for a flipped snapshot.
    """
    snapshot = project.snapshots[snapshot_id]
    heading = project.headings.get(snapshot.view)
    herd = heading.facing if heading is not None else "right"
    if snapshot.flipped:
        return "left" if herd == "right" else "right"
    return herd


def head_point(project: Project, snapshot_id: str) -> tuple[float, float]:
    """Where the skeleton's head lies on the snapshot's mask as cut.

    The head is the template's most forward joint at rest; it is taken from the snapshot's
    fit, else from the rest skeleton placed as it would face.

    Parameters
    ----------
    project : Project
    snapshot_id : str

    Returns
    -------
    (float, float)
        (x, y) in pixels of the snapshot's mask.
    """
    snapshot = project.snapshots[snapshot_id]
    template = view_template(project, snapshot.view)
    head = int(np.argmax(forward_kinematics(template)[:, 0]))
    fit = project.fits.get(snapshot_id)
    if fit is not None:
        x, y = skeleton_xy(project, fit)[head]
        return float(x - snapshot.bbox[0]), float(y - snapshot.bbox[1])
    axis = project.views[snapshot.view].axis
    left = photo_facing(project, snapshot_id) == "left"
    placement = initial_placement(snapshot.mask, template, axis, flip=left)
    x, y = placement.apply(skeleton_2d(template, None, axis))[head]
    return float(x), float(y)

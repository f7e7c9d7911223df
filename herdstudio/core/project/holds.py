"""Per-frame holds: how long a cycle's frame is shown, in frame steps (Aseprite's frame duration).

A hold of 2 shows the frame for two steps of ``1 / fps`` seconds; 0.5 for half a step.
Holds are relative to the frame rate, so the project's ``fps``, the playback speed and the
export's in-betweens keep a held frame's share of the cycle. ``Project.holds`` maps a
snapshot id to its hold; a frame not listed is held 1 step. project.json keeps them under
``holds`` (optional: files saved before it load with every frame at 1), and only the holds
that differ from 1 are written.
"""

from __future__ import annotations

import math
from typing import Any

from herdstudio.core.project.check import Checker
from herdstudio.core.project.model import Project

DEFAULT_HOLD = 1.0
"""The hold of a frame the user has not set: one frame step."""
HOLD_RANGE = (0.1, 16.0)
"""The closed range of a hold, in frame steps (the GUI's spin box and the schema use it)."""


def frame_holds(project: Project, frames: tuple[str, ...]) -> tuple[float, ...]:
    """The hold of each frame of a cycle, in frame steps.

    Parameters
    ----------
    project : Project
        Read only.
    frames : tuple of str
        Snapshot ids in cycle order.

    Returns
    -------
    tuple of float
        One hold per frame (``DEFAULT_HOLD`` where none is set).
    """
    return tuple(float(project.holds.get(sid, DEFAULT_HOLD)) for sid in frames)


def hold_problem(value: Any) -> str | None:
    """Why ``value`` cannot be a hold (None when it can).

    Parameters
    ----------
    value : object
        A number of frame steps.

    Returns
    -------
    str or None
        A message a user can act on, or None for a valid hold.
    """
    low, high = HOLD_RANGE
    if isinstance(value, bool) or not isinstance(value, int | float):
        return "must be a number of frame steps (e.g. 2 to hold a frame twice as long)"
    if not math.isfinite(value) or not low <= value <= high:
        return f"{value} is out of range: a hold is {low} to {high} frame steps"
    return None


def decode_holds(check: Checker, data: Any, project: Project) -> dict[str, float]:
    """The ``holds`` object of project.json, checked against the project's snapshots.

    Parameters
    ----------
    check : Checker
        Names the file and the field (``holds.<snapshot id>``) in every error.
    data : object
        The parsed ``holds`` value: an object of snapshot id to number.
    project : Project
        Its snapshots are already decoded.

    Returns
    -------
    dict of str to float
        Snapshot id to hold, in file order.

    Raises
    ------
    ProjectFormatError
        Not an object, or a value that is not a hold in ``HOLD_RANGE`` (such as an object a
        newer herdstudio might write).
    ProjectReferenceError
        A key that is not a snapshot of the project.
    """
    holds = {}
    for snapshot_id, value in check.as_map(data, "holds").items():
        field = f"holds.{snapshot_id}"
        check.known(snapshot_id, field, project.snapshots, "snapshot")
        problem = hold_problem(value)
        if problem is not None:
            newer = isinstance(value, dict | list | str)
            check.fail(field, problem + ("; written by a newer herdstudio?" if newer else ""))
        holds[snapshot_id] = float(value)
    return holds


def encode_holds(project: Project) -> dict[str, float]:
    """The ``holds`` object to save: the holds of existing snapshots that differ from 1.

    Parameters
    ----------
    project : Project
        Read only.

    Returns
    -------
    dict of str to float
        Snapshot id to hold, in project order.
    """
    return {
        sid: float(hold)
        for sid, hold in project.holds.items()
        if sid in project.snapshots and hold != DEFAULT_HOLD
    }

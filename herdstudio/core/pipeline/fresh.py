"""Freshness questions beside the step table: distances a hand-made order can be scored
on, and sprites (derived, never saved) built for the project as it is now."""

from __future__ import annotations

import dataclasses

from herdstudio.core.animate.sprite_set import SpriteSet, sprites_inputs
from herdstudio.core.order.ordering import distances_inputs
from herdstudio.core.pipeline.steps import same_inputs
from herdstudio.core.project.model import Distances, Project


def usable_distances(project: Project, view_id: str) -> Distances | None:
    """The view's stored distances if they still hold every usable snapshot's current mask.

    Rows of snapshots excluded since are fine (a distance depends on its two masks only,
    so leaving a snapshot out just drops its row); a new, changed or re-included snapshot
    without a current row makes the matrix unusable.

    Parameters
    ----------
    project : Project
        Read only.
    view_id : str
        The view whose distances a hand-made order is to be scored on.

    Returns
    -------
    Distances or None
        The stored matrix, or None when it is missing or out of date.
    """
    distances = project.distances.get(view_id)
    if distances is None:
        return None
    known = set(distances.snapshot_ids)
    if any(not s.excluded and s.id not in known for s in project.snapshots_of(view_id)):
        return None
    probe = dataclasses.replace(
        project,
        snapshots={
            sid: (dataclasses.replace(s, excluded=sid not in known) if s.view == view_id else s)
            for sid, s in project.snapshots.items()
        },
    )
    return (
        distances if same_inputs(distances, lambda: distances_inputs(probe, view_id))[0] else None
    )


def sprites_current(project: Project, sprites: SpriteSet, *, max_side: int | None) -> bool:
    """Whether ``sprites`` are what ``build_sprites`` would build for their view now.

    Parameters
    ----------
    project : Project
        Read only.
    sprites : SpriteSet
        A view's sprites, built with ``max_side`` and the project's other defaults.
    max_side : int or None
        The longest side they were built with.

    Returns
    -------
    bool
        False when anything they were built from changed (masks, fits, cycle, photo).
    """
    return same_inputs(sprites, lambda: sprites_inputs(project, sprites.view, max_side=max_side))[0]

"""Helpers for handing project data to background jobs.

A job runs in a worker thread while the user keeps editing, so it must not read the
live ``Project``: ``detached`` gives it a shallow copy. The values inside are frozen,
so copying the dicts is enough for the worker to see one consistent state.
"""

from __future__ import annotations

import dataclasses

from herdstudio.core.project.model import Progress, Project


def detached(project: Project) -> Project:
    """A copy of ``project`` that later GUI edits do not change (values are shared)."""
    return dataclasses.replace(
        project,
        views=dict(project.views),
        snapshots=dict(project.snapshots),
        constraints=dict(project.constraints),
        distances=dict(project.distances),
        cycles=dict(project.cycles),
        fits=dict(project.fits),
    )


def stage(progress: Progress, start: int, end: int, scale: int = 1000) -> Progress:
    """Map a step's own ``progress(done, total)`` onto ``[start, end]`` of ``scale``."""

    def report(done: int, total: int) -> None:
        fraction = done / total if total else 1.0
        progress(start + round((end - start) * fraction), scale)

    return report

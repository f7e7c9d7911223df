"""Handing project data to background jobs.

A job runs in a worker thread while the user keeps editing, so it must not read the
live ``Project``: ``detached`` gives it ``Project.detached()``, a copy of the tables
(the values inside are frozen and shared), so the worker sees one consistent state.
A job made of several steps splits its progress with ``core.progress.span``.
"""

from __future__ import annotations

from herdstudio.core.project.model import Project


def detached(project: Project) -> Project:
    """A copy of ``project`` that later GUI edits do not change (values are shared)."""
    return project.detached()

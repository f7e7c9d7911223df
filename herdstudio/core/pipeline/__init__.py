"""The one freshness rule, and the whole method headless on top of it.

Steps, in order, per view: the ``heading`` (which way each animal faces; snapshots facing
away from the herd are flipped, see ``pose.heading``; skipped when the project's
``auto_heading`` is off), shape ``distances``, the ``cycle``, a ``fit`` per snapshot of
the cycle; then the ``link`` (only when exactly two views have a cycle) and the
``sprites``. ``STEP_TABLE`` holds each step once: the project field its result lives in,
its inputs' fingerprint, its compute and its stale line.

``status`` says, per step and key, whether a result is ``missing``, ``stale``,
``hand-kept`` or ``up to date``: a result is up to date when its ``inputs`` fingerprint
equals what the step's fingerprint function computes for the project now, so a changed
mask or parameter never leaves a stale result unnoticed; a fit marked ``manual`` (a hand
correction) is hand-kept. ``ensure`` computes what ``status`` calls missing or stale on a
detached copy and returns the new results as one ``Edit`` (``PipelineReport.edit``): the
GUI pushes it as one undo step, the CLI applies it and saves (``commit``). The CLI
(``run``, ``link``, ``info``, ``export``), the screenshot path and the GUI panels all ask
these functions, and no other module compares fingerprints.

``is_fresh`` asks the rule for one stored result (a hand-kept fit too); ``usable_distances``
(the distances a hand-made order is scored on) and ``sprites_current`` (the playback's
sprites, derived and never saved) ask it for what is not a step of the table.

``run_pipeline`` is the headless whole: ``ensure`` of every step plus the sprites,
committed into the project and saved when it has a folder and anything changed, also when
a later step fails or is cancelled, so finished work is never lost. Sprites are derived
and quick: they are rebuilt every run and returned in the report, not saved.
"""

from __future__ import annotations

import time
from collections.abc import Collection, Iterable
from pathlib import Path

from herdstudio.core.pipeline.fresh import sprites_current, usable_distances
from herdstudio.core.pipeline.report import (
    STEP_UNITS,
    Action,
    Log,
    PipelineReport,
    State,
    Status,
    Step,
    StepRecord,
    edit_text,
)
from herdstudio.core.pipeline.run import Run
from herdstudio.core.pipeline.steps import (
    STEP_TABLE,
    STEPS,
    VIEW_STEPS,
    StepSpec,
    changes_between,
    is_fresh,
    keys_of,
    link_status,
    result_state,
    views_of,
)
from herdstudio.core.project.disk.io import save_project
from herdstudio.core.project.edit import Edit
from herdstudio.core.project.model import Progress, Project

__all__ = [
    "STEPS",
    "STEP_TABLE",
    "STEP_UNITS",
    "VIEW_STEPS",
    "Action",
    "PipelineReport",
    "State",
    "Status",
    "Step",
    "StepRecord",
    "StepSpec",
    "commit",
    "ensure",
    "is_current",
    "is_fresh",
    "run_pipeline",
    "sprites_current",
    "stale_results",
    "status",
    "usable_distances",
]


def status(
    project: Project,
    steps: Iterable[Step] = STEPS,
    *,
    views: Iterable[str] | None = None,
    keys: Iterable[str] | None = None,
) -> list[Status]:
    """The state of every saved result ``ensure`` would look at, per step and key.

    Parameters
    ----------
    project : Project
        Read only.
    steps : iterable of {"heading", "distances", "cycle", "fit", "link"}
        The steps to report, always in the order of ``STEPS``.
    views : iterable of str, optional
        Only these views (default: every view with a snapshot that is not excluded).
    keys : iterable of str, optional
        Report exactly these keys for each step instead: view ids for ``heading``,
        ``distances`` and ``cycle``, snapshot ids for ``fit`` (a snapshot outside any
        cycle too); ignored for ``link``, whose key is the two views joined by ``+``.

    Returns
    -------
    list of Status
        By default ``heading`` (when ``auto_heading`` is on), ``distances`` and ``cycle``
        per view, ``fit`` per snapshot of each view's current cycle, and ``link`` when two
        views have a cycle or a link exists. A result downstream of a stale one is only
        called stale once its own inputs differ, so a run of the first stale step can make
        the list grow.
    """
    wanted = set(steps)
    chosen = views_of(project, views)
    out: list[Status] = []
    for step in STEPS:
        if step not in wanted or (step == "heading" and not project.parameters.auto_heading):
            continue
        if step == "link":
            out += link_status(project)
            continue
        listed = list(keys) if keys is not None else keys_of(project, step, chosen)
        out += [result_state(project, step, key) for key in listed]
    return out


def is_current(project: Project, step: Step, key: str = "") -> bool:
    """Whether the saved result of one step and key is up to date (hand-kept counts).

    Parameters
    ----------
    project : Project
        Read only.
    step : {"heading", "distances", "cycle", "fit", "link"}
        The step.
    key : str
        The view id, or the snapshot id of a fit; ignored for ``link``.

    Returns
    -------
    bool
        False when the result is missing or stale (a link also when a linked view lost
        its cycle).
    """
    if step == "link":
        entries = link_status(project)
        return bool(entries) and entries[0].state == "up to date"
    return result_state(project, step, key).state in ("up to date", "hand-kept")


def stale_results(project: Project) -> list[str]:
    """One line for each result ``status`` calls stale (missing ones are not listed).

    Parameters
    ----------
    project : Project
        Read only.

    Returns
    -------
    list of str
        The steps' stale lines, e.g. ``"the cycle of view 'side' is stale"``.
    """
    return [
        STEP_TABLE[s.step].stale.format(key=s.key) for s in status(project) if s.state == "stale"
    ]


def ensure(
    project: Project,
    steps: Iterable[Step] = STEPS,
    *,
    views: Iterable[str] | None = None,
    keys: Iterable[str] | None = None,
    force: bool | Collection[Step] = False,
    hand_kept: bool = False,
    progress: Progress | None = None,
    log: Log | None = None,
    sprites: bool = False,
    report: PipelineReport | None = None,
) -> PipelineReport:
    """Compute the results of ``steps`` that ``status`` calls missing or stale, in order,
    without changing ``project``: the new results come back as ``report.edit``.

    Parameters
    ----------
    project : Project
        Read only: the steps run on a detached copy.
    steps : iterable of {"heading", "distances", "cycle", "fit", "link"}
        Which steps to bring up to date (a step missing from it is neither computed nor
        checked, so e.g. ``("fit", "link")`` fits the current cycles as they are).
    views : iterable of str, optional
        Only these views (default: every view with a snapshot that is not excluded); the
        link is always that of the project's two views with a cycle.
    keys : iterable of str, optional
        Exactly these keys for each step instead (as in ``status``), e.g. the snapshot ids
        to fit whether or not they are in a cycle.
    force : bool or collection of steps
        Recompute every result (of these steps), hand-kept fits included.
    hand_kept : bool
        Recompute hand-kept fits too (fresh results are still reused).
    progress : callable ``(done, total) -> None``, optional
        Spans the whole call; it may raise ``Cancelled``.
    log : callable ``(line) -> None``, optional
        Receives a line for each step that did something (reused ones are only counted).
    sprites : bool
        Also build each view's sprites from the new results (``report.sprites``).
    report : PipelineReport, optional
        Filled as the steps finish, so a caller still holds the finished work (its
        ``edit``) when a later step raises.

    Returns
    -------
    PipelineReport
        One ``StepRecord`` per step and key; ``edit`` holds every changed result (and
        the flips of the heading step) as one ``Edit`` with a summary as its text.

    Raises
    ------
    HerdstudioError
        The first step that cannot be computed; ``Cancelled`` when ``progress`` cancels.
    """
    report = report if report is not None else PipelineReport()
    forced = set(STEPS if force is True else force or ())
    work = project.detached()
    started = time.perf_counter()
    try:
        Run(work, report, progress, log, forced, hand_kept).run(set(steps), views, keys, sprites)
    finally:
        changes = changes_between(project, work)
        report.edit = Edit(edit_text(report), changes) if changes else None
        report.seconds = time.perf_counter() - started
    return report


def commit(project: Project, report: PipelineReport, *, save: bool = False) -> Path | None:
    """Apply ``report.edit`` to ``project`` and, with ``save``, save it.

    Parameters
    ----------
    project : Project
        Changed in place.
    report : PipelineReport
        What ``ensure`` computed (nothing happens when its ``edit`` is None).
    save : bool
        Save when the project has a folder and anything changed.

    Returns
    -------
    pathlib.Path or None
        Where it was saved (also recorded in ``report.saved``).
    """
    if report.edit is None:
        return None
    report.edit.apply(project)
    if save and project.folder is not None:
        report.saved = save_project(project)
    return report.saved


def run_pipeline(
    project: Project,
    steps: Iterable[Step] = STEPS,
    *,
    views: Iterable[str] | None = None,
    sprites: bool = True,
    progress: Progress | None = None,
    force: bool = False,
    log: Log | None = None,
    save: bool = True,
) -> PipelineReport:
    """``ensure`` committed into ``project`` and saved: the headless whole, for the CLI.

    The finished steps are committed and saved also when a later one fails or is
    cancelled, so finished work is never lost.

    Parameters
    ----------
    project : Project
        Changed in place: the new results are applied to it.
    steps, views, progress, force, log
        As in ``ensure``.
    sprites : bool
        Also build each view's sprites (rebuilt every run, returned in
        ``PipelineReport.sprites``, never saved).
    save : bool
        Save the project when it has a folder and anything changed.

    Returns
    -------
    PipelineReport

    Raises
    ------
    HerdstudioError
        The first step that cannot be computed, after saving the steps that finished.
    """
    report = PipelineReport()
    try:
        ensure(
            project,
            steps,
            views=views,
            force=force,
            progress=progress,
            log=log,
            sprites=sprites,
            report=report,
        )
    finally:
        commit(project, report, save=save)
    return report

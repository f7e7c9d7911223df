"""The one freshness rule, and the whole method headless on top of it.

Steps, in order, per view: the ``heading`` (which way each animal faces; snapshots facing
away from the herd are flipped, see ``pose.heading``; skipped when the project's
``auto_heading`` is off), shape ``distances``, the ``cycle``, a ``fit`` per snapshot of
the cycle; then the ``link`` (only when exactly two views have a cycle) and the
``sprites``. ``status`` says, per step and key, whether a result is ``missing``,
``stale``, ``hand-kept`` or ``up to date``: a result is up to date when its ``inputs``
fingerprint equals what the step function (``heading.heading_inputs``,
``ordering.*_inputs``, ``posing.*_inputs``) computes for the project now, so a changed
mask or parameter never leaves a stale result unnoticed; a fit marked ``manual`` (a hand
correction) is hand-kept. ``ensure`` computes what ``status`` calls missing or stale
(everything with ``force``) and reuses the rest; the CLI (``run``, ``link``, ``info``,
``export``), the screenshot path and the GUI panels all ask these two functions, and no
other module compares fingerprints.

The results go into the project (``project.distances``, ``.cycles``, ``.fits``,
``.link``) and the project is saved with ``project_io.save_project`` when it has a
folder and anything changed, also when a later step fails or is cancelled, so finished
work is never lost. Sprites are derived and quick: they are rebuilt every run and
returned in the report for the export, not saved.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from herdstudio.core.animate.sprites import SpriteSet, build_sprites
from herdstudio.core.errors import HerdstudioError
from herdstudio.core.order import ordering
from herdstudio.core.pose import heading, posing
from herdstudio.core.progress import span
from herdstudio.core.project.io import save_project
from herdstudio.core.project.model import Progress, Project

Step = Literal["heading", "distances", "cycle", "fit", "link"]
State = Literal["missing", "stale", "hand-kept", "up to date"]
Action = Literal["computed", "reused", "kept", "skipped"]
Log = Callable[[str], None]
STEPS: tuple[Step, ...] = ("heading", "distances", "cycle", "fit", "link")
"""The steps whose results are saved in the project, in the order they depend on."""
STEP_UNITS = 1000
"""Progress units per step (the inner progress of a long step is spread over them)."""


@dataclass(frozen=True, slots=True)
class Status:
    """One saved result's state: ``step``, ``key`` (a view, a snapshot id, or ``a+b``)."""

    step: Step
    key: str
    state: State
    note: str = ""

    @property
    def needed(self) -> bool:
        """Whether ``ensure`` computes it (without ``force``)."""
        return self.state in ("missing", "stale")


@dataclass(frozen=True, slots=True)
class StepRecord:
    """One step's outcome: ``step`` (distances, cycle, fit, link, sprites), ``key``."""

    step: str
    key: str
    action: Action
    seconds: float = 0.0
    note: str = ""


@dataclass
class PipelineReport:
    """What ``run_pipeline`` did, the sprites it built, and where it saved."""

    records: list[StepRecord] = field(default_factory=list)
    sprites: dict[str, SpriteSet] = field(default_factory=dict)
    saved: Path | None = None
    seconds: float = 0.0

    def count(self, action: Action, step: str | None = None) -> int:
        return sum(1 for r in self.records if r.action == action and step in (None, r.step))

    @property
    def changed(self) -> bool:
        """Whether any saved result was computed (sprites do not count)."""
        return any(r.action == "computed" and r.step != "sprites" for r in self.records)

    def summary(self) -> list[str]:
        """One line per step kind: how many were computed and reused, and the time."""
        lines = []
        for step in ("heading", "distances", "cycle", "fit", "link", "sprites"):
            records = [r for r in self.records if r.step == step]
            if not records:
                continue
            parts = [
                f"{n} {action}"
                for action in ("computed", "reused", "kept", "skipped")
                if (n := sum(1 for r in records if r.action == action))
            ]
            seconds = sum(r.seconds for r in records)
            lines.append(f"{step:<9} {', '.join(parts)} ({seconds:.1f} s)")
        lines += [f"note: {r.step} {r.key}: {r.note}" for r in self.records if r.note]
        return lines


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
        views have a cycle or a link exists.
        A result downstream of a stale one is only called stale once its own inputs
        differ, so a run of the first stale step can make the list grow.
    """
    wanted = set(steps)
    chosen = _views(project, views)
    out: list[Status] = []
    for step in STEPS:
        if step not in wanted:
            continue
        if step == "link":
            out += _link_status(project)
            continue
        if step == "heading" and not project.parameters.auto_heading:
            continue
        listed = list(keys) if keys is not None else _keys(project, step, chosen)
        out += [_state(project, step, key) for key in listed]
    return out


def ensure(
    project: Project,
    steps: Iterable[Step] = STEPS,
    *,
    views: Iterable[str] | None = None,
    force: bool = False,
    progress: Progress | None = None,
    log: Log | None = None,
    save: bool = False,
) -> PipelineReport:
    """Compute the results of ``steps`` that ``status`` calls missing or stale, in order.

    Parameters
    ----------
    project : Project
        Changed in place: ``headings`` (and the flips of snapshots facing away),
        ``distances``, ``cycles``, ``fits`` and ``link`` get the new results; the rest is
        reused.
    steps : iterable of {"heading", "distances", "cycle", "fit", "link"}
        Which steps to bring up to date (a step missing from it is neither computed nor
        checked, so e.g. ``("fit", "link")`` fits the current cycles as they are).
    views : iterable of str, optional
        Only these views (default: every view with a snapshot that is not excluded); the
        link is always that of the project's two views with a cycle.
    force : bool
        Recompute everything, hand-kept fits included.
    progress : callable ``(done, total) -> None``, optional
        Spans the whole call; it may raise ``Cancelled``.
    log : callable ``(line) -> None``, optional
        Receives a line for each step that did something (reused ones are only counted).
    save : bool
        Save the project (when it has a folder and anything changed), also when a step
        fails or is cancelled, so finished work is never lost.

    Returns
    -------
    PipelineReport
        One ``StepRecord`` per step and key.

    Raises
    ------
    HerdstudioError
        The first step that cannot be computed (after saving the finished ones when
        ``save``); ``Cancelled`` when ``progress`` cancels.
    """
    return _run(project, set(steps), views, force, progress, log, save, sprites=False)


def run_pipeline(
    project: Project,
    *,
    progress: Progress | None = None,
    force: bool = False,
    log: Log | None = None,
    save: bool = True,
) -> PipelineReport:
    """Bring every result of ``project`` up to date, build the sprites, save.

    ``ensure`` of every step followed by the sprites of each view (rebuilt every run,
    returned in ``PipelineReport.sprites``, never saved); the arguments are those of
    ``ensure``, but ``save`` defaults to True.

    Raises
    ------
    HerdstudioError
        The first step that cannot be computed, after saving the steps that finished.
    """
    return _run(project, set(STEPS), None, force, progress, log, save, sprites=True)


_STALE_LINES = {
    "heading": "the heading of view {key!r} is stale",
    "distances": "the shape distances of view {key!r} are stale",
    "cycle": "the cycle of view {key!r} is stale",
    "fit": "the fit of snapshot {key!r} is stale",
    "link": "the link of the two views is stale",
}


def stale_results(project: Project) -> list[str]:
    """One line for each result ``status`` calls stale (missing ones are not listed)."""
    return [_STALE_LINES[s.step].format(key=s.key) for s in status(project) if s.state == "stale"]


def _views(project: Project, views: Iterable[str] | None) -> list[str]:
    """The views a run works on: those with a snapshot that is not excluded."""
    chosen = project.views if views is None else [v for v in views if v in project.views]
    return [v for v in chosen if project.snapshots_of(v, include_excluded=False)]


def _keys(project: Project, step: Step, views: list[str]) -> list[str]:
    """Default keys of a step: the views, or the snapshots of their current cycles."""
    if step == "heading":
        return list(views) if project.parameters.auto_heading else []
    if step != "fit":
        return list(views)
    return [sid for v in views if v in project.cycles for sid in project.cycles[v].order]


def _stored(project: Project, step: Step, key: str):
    if step == "heading":
        return project.headings.get(key)
    if step == "distances":
        return project.distances.get(key)
    if step == "cycle":
        return project.cycles.get(key)
    return project.fits.get(key)


def _current_inputs(project: Project, step: Step, key: str) -> str:
    if step == "heading":
        return heading.heading_inputs(project, key)
    if step == "distances":
        return ordering.distances_inputs(project, key)
    if step == "cycle":
        return ordering.cycle_inputs(project, key)
    if step == "fit":
        return posing.fit_inputs(project, key)
    return posing.link_inputs(project)


def _state(project: Project, step: Step, key: str) -> Status:
    """The freshness rule itself, for one result."""
    result = project.link if step == "link" else _stored(project, step, key)
    if result is None:
        return Status(step, key, "missing")
    try:
        fresh, note = result.inputs == _current_inputs(project, step, key), ""
    except HerdstudioError as error:  # e.g. its template file is gone: it cannot be current
        fresh, note = False, str(error)
    if step == "fit" and result.manual:
        note = "" if fresh else "hand-corrected fit kept; its inputs changed"
        return Status(step, key, "hand-kept", note)
    return Status(step, key, "up to date" if fresh else "stale", note)


def _link_status(project: Project) -> list[Status]:
    """The link's state: missing when two views have a cycle, stale when a view lost it."""
    with_cycles = [v for v in project.views if v in project.cycles]
    link = project.link
    if link is None:
        return [Status("link", "+".join(with_cycles), "missing")] if len(with_cycles) == 2 else []
    key = "+".join(link.views)
    if set(link.views) - set(with_cycles):
        return [Status("link", key, "stale", "a linked view has no cycle")]
    return [_state(project, "link", key)]


_HEADING_OFF = "auto heading is off"


class _Runner:
    """Carries the progress bookkeeping across steps."""

    def __init__(self, total: int, progress: Progress | None, log: Log | None) -> None:
        self.total, self.done, self.progress, self.log = total, 0, progress, log
        self.report = PipelineReport()

    def record(self, record: StepRecord) -> None:
        self.report.records.append(record)
        self.done += 1
        if self.progress is not None:
            self.progress(self.done * STEP_UNITS, self.total * STEP_UNITS)
        if self.log is not None and (record.action != "reused" or record.note):
            timing = f" in {record.seconds:.1f} s" if record.action == "computed" else ""
            note = f" ({record.note})" if record.note else ""
            what = f"{record.step} {record.key}: {record.action}"
            self.log(f"[{self.done}/{self.total}] {what}{timing}{note}")

    def timed(self, step: str, key: str, compute: Callable[[Progress | None], str]) -> None:
        """Run one step with its share of the progress; ``compute`` returns a note."""
        start = self.done * STEP_UNITS
        part = span(self.progress, start, start + STEP_UNITS - 1, self.total * STEP_UNITS)
        started = time.perf_counter()
        note = compute(part)
        self.record(StepRecord(step, key, "computed", time.perf_counter() - started, note))

    def bring_up_to_date(self, project: Project, entry: Status, force: bool) -> None:
        """Reuse, keep or compute one result, as ``entry`` and ``force`` say."""
        if entry.state == "hand-kept" and not force:
            self.record(StepRecord(entry.step, entry.key, "kept", note=entry.note))
        elif not (force or entry.needed):
            self.record(StepRecord(entry.step, entry.key, "reused"))
        else:
            self.timed(entry.step, entry.key, lambda part: _compute(project, entry, part))


def _compute(project: Project, entry: Status, progress: Progress | None) -> str:
    step, key = entry.step, entry.key
    if step == "heading":
        estimate = heading.compute_heading(project, key, progress=progress)
        flipped = heading.apply_heading(project, estimate, project.headings.get(key))
        return f"flipped {', '.join(flipped)} to face {estimate.facing}" if flipped else ""
    if step == "distances":
        project.distances[key] = ordering.compute_distances(project, key, progress=progress)
    elif step == "cycle":
        project.cycles[key] = ordering.compute_cycle(project, key, progress=progress)
    elif step == "fit":
        project.fits[key] = posing.compute_fit(project, key, progress=progress)
    else:
        project.link = posing.compute_link(project)
    return ""


def _run(
    project: Project,
    steps: set[str],
    views: Iterable[str] | None,
    force: bool,
    progress: Progress | None,
    log: Log | None,
    save: bool,
    *,
    sprites: bool,
) -> PipelineReport:
    started = time.perf_counter()
    chosen = _views(project, views)
    ordering_steps = [s for s in ("heading", "distances", "cycle") if s in steps]
    runner = _Runner(_planned_steps(project, chosen, steps, sprites), progress, log)
    try:
        for view in chosen:
            for step in ordering_steps:  # each checked only now: the cycle reads the distances
                if step == "heading" and not project.parameters.auto_heading:
                    runner.record(StepRecord("heading", view, "skipped", note=_HEADING_OFF))
                    continue
                runner.bring_up_to_date(project, _state(project, step, view), force)
        if "fit" in steps:
            fits = _keys(project, "fit", chosen)
            runner.total = runner.done + len(fits) + ("link" in steps) + sprites * len(chosen)
            for sid in fits:
                runner.bring_up_to_date(project, _state(project, "fit", sid), force)
        if "link" in steps:
            _link(project, runner, force)
        for view in chosen if sprites else ():
            runner.timed("sprites", view, lambda part, v=view: _sprites(project, v, runner, part))
    finally:
        report = runner.report
        if save and project.folder is not None and report.changed:
            report.saved = save_project(project)
        report.seconds = time.perf_counter() - started
    return report


def _planned_steps(project: Project, views: list[str], steps: set[str], sprites: bool) -> int:
    """How many steps a run has, for the progress total (refined once cycles are known).

    A view's fits are guessed as its stored cycle's length (what a re-run fits), else as
    its usable snapshots, so the total seldom changes mid-run.
    """
    per_view = len(steps & {"heading", "distances", "cycle"}) + sprites
    fits = sum(
        len(project.cycles[v].order)
        if v in project.cycles
        else len(project.snapshots_of(v, include_excluded=False))
        for v in views
    )
    return per_view * len(views) + ("fit" in steps) * fits + ("link" in steps)


def _link(project: Project, runner: _Runner, force: bool) -> None:
    """The link between the two views' cycles; skipped (and cleared) otherwise."""
    with_cycles = [v for v in project.views if v in project.cycles]
    if len(with_cycles) != 2:
        note = "needs exactly two views with a cycle" if len(with_cycles) > 2 else ""
        if project.link is not None and set(project.link.views) - set(with_cycles):
            project.link = None  # it names a view that no longer has a cycle
        count = len(with_cycles)
        key = f"({count} view{'' if count == 1 else 's'} with a cycle)"
        runner.record(StepRecord("link", key, "skipped", note=note))
        return
    runner.bring_up_to_date(project, _link_status(project)[0], force)


def _sprites(project: Project, view: str, runner: _Runner, progress: Progress | None) -> str:
    """The view's sprites; the note says when the photo is missing (silhouettes)."""
    sprites = build_sprites(project, view, progress=progress)
    runner.report.sprites[view] = sprites
    return "no photo found: silhouettes of the masks" if sprites.source == "silhouette" else ""

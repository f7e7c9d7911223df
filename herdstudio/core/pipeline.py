"""The whole method headless: compute what is missing or stale, reuse the rest, save.

Steps, in order, per view: the ``heading`` (which way each animal faces; snapshots
facing away from the herd are flipped, see ``heading``), shape ``distances``, the
``cycle``, a ``fit`` per snapshot of the cycle; then the ``link`` (only when exactly
two views have a cycle) and the ``sprites``. A result is reused when its ``inputs``
fingerprint equals what the step function (``ordering.*_inputs``, ``posing.*_inputs``)
computes for the project now; otherwise it is recomputed, so a changed mask or
parameter never leaves a stale result. Fits marked ``manual`` (a hand correction) are
kept unless ``force``.

The results go into the project (``project.distances``, ``.cycles``, ``.fits``,
``.link``) and the project is saved with ``project_io.save_project`` when it has a
folder and anything changed, also when a later step fails or is cancelled, so finished
work is never lost. Sprites are derived and quick: they are rebuilt every run and
returned in the report for the export, not saved.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from herdstudio.core.animate.sprites import SpriteSet, build_sprites
from herdstudio.core.order import ordering
from herdstudio.core.pose import heading, posing
from herdstudio.core.project.io import save_project
from herdstudio.core.project.model import Progress, Project

Action = Literal["computed", "reused", "kept", "skipped"]
Log = Callable[[str], None]
STEP_UNITS = 1000
"""Progress units per step (the inner progress of a long step is spread over them)."""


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


class _Runner:
    """Carries the progress bookkeeping across steps."""

    def __init__(self, total: int, progress: Progress | None, log: Log | None) -> None:
        self.total, self.done, self.progress, self.log = total, 0, progress, log
        self.report = PipelineReport()

    def inner(self, done: int, total: int) -> None:
        if self.progress is not None and total > 0:
            part = min(STEP_UNITS - 1, int(STEP_UNITS * done / total))
            self.progress(self.done * STEP_UNITS + part, self.total * STEP_UNITS)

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

    def run(self, step: str, key: str, fresh: bool, compute: Callable[[], None]) -> None:
        if fresh:
            self.record(StepRecord(step, key, "reused"))
            return
        started = time.perf_counter()
        compute()
        self.record(StepRecord(step, key, "computed", time.perf_counter() - started))


def run_pipeline(
    project: Project,
    *,
    progress: Progress | None = None,
    force: bool = False,
    log: Log | None = None,
    save: bool = True,
) -> PipelineReport:
    """Bring every result of ``project`` up to date (see the module docstring).

    ``progress(done, total)`` spans the whole run and may raise ``Cancelled``; ``log``
    receives a line for each step that did something (reused ones are only counted).
    Raises the step's ``HerdstudioError`` (after saving the
    steps that finished) when one cannot be computed.
    """
    started = time.perf_counter()
    views = [v for v in project.views if project.snapshots_of(v, include_excluded=False)]
    runner = _Runner(_planned_steps(project, views), progress, log)
    try:
        for view in views:
            _order_view(project, view, runner, force)
        fits = sum(len(project.cycles[v].order) for v in views)
        runner.total = runner.done + fits + 1 + len(views)  # now that the cycles are known
        for view in views:
            _fit_view(project, view, runner, force)
        _link(project, runner, force)
        for view in views:
            _sprites(project, view, runner)
    finally:
        report = runner.report
        if save and project.folder is not None and report.changed:
            report.saved = save_project(project)
        report.seconds = time.perf_counter() - started
    return report


def stale_results(project: Project) -> list[str]:
    """What ``run_pipeline`` would recompute, one line each (missing results not listed).

    A result downstream of a stale one is only named once its own inputs differ, so the
    list can grow after a run of the first stale step; it is empty when all is fresh.
    """
    out = []
    for view in project.views:
        distances, cycle = project.distances.get(view), project.cycles.get(view)
        if distances is not None and distances.inputs != ordering.distances_inputs(project, view):
            out.append(f"the shape distances of view {view!r} are stale")
        if cycle is not None and cycle.inputs != ordering.cycle_inputs(project, view):
            out.append(f"the cycle of view {view!r} is stale")
        for sid in cycle.order if cycle is not None else ():
            fit = project.fits.get(sid)
            if fit is not None and not fit.manual and fit.inputs != posing.fit_inputs(project, sid):
                out.append(f"the fit of snapshot {sid!r} is stale")
    link = project.link
    linked = link is not None and all(v in project.cycles for v in link.views)
    if linked and link.inputs != posing.link_inputs(project):
        out.append("the link of the two views is stale")
    return out


def _planned_steps(project: Project, views: list[str]) -> int:
    """How many steps a run has, for the progress total (refined once cycles are known)."""
    fits = sum(len(project.snapshots_of(v, include_excluded=False)) for v in views)
    return 4 * len(views) + fits + 1


def _heading(project: Project, view: str, runner: _Runner, force: bool) -> None:
    """Estimate which way the view's animals face and flip those facing away (auto only)."""
    if not project.parameters.auto_heading:
        runner.record(StepRecord("heading", view, "skipped", note="auto heading is off"))
        return
    previous = project.headings.get(view)
    fresh = not force and previous is not None
    if fresh and previous.inputs == heading.heading_inputs(project, view):
        runner.record(StepRecord("heading", view, "reused"))
        return
    started = time.perf_counter()
    estimate = heading.compute_heading(project, view, progress=runner.inner)
    flipped = heading.apply_heading(project, estimate, previous)
    note = f"flipped {', '.join(flipped)} to face {estimate.facing}" if flipped else ""
    seconds = time.perf_counter() - started
    runner.record(StepRecord("heading", view, "computed", seconds, note))


def _order_view(project: Project, view: str, runner: _Runner, force: bool) -> None:
    """Heading, distances and cycle of one view."""
    _heading(project, view, runner, force)
    current = ordering.distances_inputs(project, view)
    distances = project.distances.get(view)
    fresh = not force and distances is not None and distances.inputs == current

    def distances_step() -> None:
        project.distances[view] = ordering.compute_distances(project, view, progress=runner.inner)

    runner.run("distances", view, fresh, distances_step)
    current = ordering.cycle_inputs(project, view)
    cycle = project.cycles.get(view)
    fresh = not force and cycle is not None and cycle.inputs == current

    def cycle_step() -> None:
        project.cycles[view] = ordering.compute_cycle(project, view, progress=runner.inner)

    runner.run("cycle", view, fresh, cycle_step)


def _fit_view(project: Project, view: str, runner: _Runner, force: bool) -> None:
    """A fit for every snapshot of the view's cycle (hand-corrected fits are kept)."""
    for snapshot_id in project.cycles[view].order:
        fit = project.fits.get(snapshot_id)
        current = posing.fit_inputs(project, snapshot_id)
        if fit is not None and fit.manual and not force:
            note = "" if fit.inputs == current else "hand-corrected fit kept; its inputs changed"
            runner.record(StepRecord("fit", snapshot_id, "kept", note=note))
            continue
        fresh = not force and fit is not None and fit.inputs == current

        def fit_step(sid: str = snapshot_id) -> None:
            project.fits[sid] = posing.compute_fit(project, sid, progress=runner.inner)

        runner.run("fit", snapshot_id, fresh, fit_step)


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
    current = posing.link_inputs(project)
    fresh = not force and project.link is not None and project.link.inputs == current

    def link_step() -> None:
        project.link = posing.compute_link(project)

    runner.run("link", "+".join(with_cycles), fresh, link_step)


def _sprites(project: Project, view: str, runner: _Runner) -> None:
    """The view's sprites, noting when the photo is missing (silhouettes)."""
    started = time.perf_counter()
    sprites = build_sprites(project, view, progress=runner.inner)
    runner.report.sprites[view] = sprites
    note = "no photo found: silhouettes of the masks" if sprites.source == "silhouette" else ""
    runner.record(StepRecord("sprites", view, "computed", time.perf_counter() - started, note))

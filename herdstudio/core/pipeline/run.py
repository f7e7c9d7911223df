"""One ``ensure`` run: the steps in order on a detached project, with their progress."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable

from herdstudio.core.animate.sprites import build_sprites
from herdstudio.core.pipeline.report import STEP_UNITS, Log, PipelineReport, Status, StepRecord
from herdstudio.core.pipeline.steps import (
    STEP_TABLE,
    VIEW_STEPS,
    keys_of,
    link_status,
    result_state,
    views_of,
)
from herdstudio.core.progress import span
from herdstudio.core.project.model import Progress, Project

_HEADING_OFF = "auto heading is off"


class Run:
    """One ``ensure``: the steps in order on the detached ``project``, and their progress.

    Parameters
    ----------
    project : Project
        The detached copy the steps compute on.
    report : PipelineReport
        Filled in as the steps run.
    progress : callable ``(done, total) -> None`` or None
        Over all steps; may raise ``Cancelled``.
    log : callable or None
        Receives one line per step record (reused ones only with a note).
    forced : set of str
        Steps recomputed even when up to date.
    hand_kept : bool
        Recompute hand-corrected fits too (they are kept otherwise), as ``ensure``'s.
    """

    def __init__(
        self,
        project: Project,
        report: PipelineReport,
        progress: Progress | None,
        log: Log | None,
        forced: set[str],
        hand_kept: bool,
    ) -> None:
        self.project, self.report, self.progress, self.log = project, report, progress, log
        self.forced, self.hand_kept = forced, hand_kept
        self.total = self.done = 0

    def run(
        self,
        steps: set[str],
        views: Iterable[str] | None,
        keys: Iterable[str] | None,
        sprites: bool,
    ) -> None:
        project = self.project
        chosen = views_of(project, views)
        listed = None if keys is None else list(keys)
        self.total = _planned_steps(project, chosen, steps, sprites, listed)
        for view in chosen if listed is None else ():
            for step in (s for s in VIEW_STEPS if s in steps):  # checked only now: in order
                if step == "heading" and not project.parameters.auto_heading:
                    self.record(StepRecord("heading", view, "skipped", note=_HEADING_OFF))
                    continue
                self.bring_up_to_date(result_state(project, step, view))
        for step in (s for s in VIEW_STEPS if s in steps) if listed is not None else ():
            for key in listed:
                self.bring_up_to_date(result_state(project, step, key))
        if "fit" in steps:
            fits = listed if listed is not None else keys_of(project, "fit", chosen)
            self.total = self.done + len(fits) + ("link" in steps) + sprites * len(chosen)
            for sid in fits:
                self.bring_up_to_date(result_state(project, "fit", sid))
        if "link" in steps:
            self.link()
        for view in chosen if sprites else ():
            self.timed("sprites", view, lambda part, v=view: self.sprites(v, part))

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

    def bring_up_to_date(self, entry: Status) -> None:
        """Reuse, keep or compute one result, as ``entry`` and the forcing say."""
        forced = entry.step in self.forced
        if entry.state == "hand-kept" and not (forced or self.hand_kept):
            self.record(StepRecord(entry.step, entry.key, "kept", note=entry.note))
        elif entry.state == "up to date" and not forced:
            self.record(StepRecord(entry.step, entry.key, "reused"))
        else:
            spec = STEP_TABLE[entry.step]
            self.timed(entry.step, entry.key, lambda p: spec.compute(self.project, entry.key, p))

    def link(self) -> None:
        """The link between the two views' cycles; skipped (and cleared) otherwise."""
        project = self.project
        with_cycles = [v for v in project.views if v in project.cycles]
        if len(with_cycles) == 2:
            self.bring_up_to_date(link_status(project)[0])
            return
        if project.link is not None and set(project.link.views) - set(with_cycles):
            project.link = None  # it names a view that no longer has a cycle
        count = len(with_cycles)
        key = f"({count} view{'' if count == 1 else 's'} with a cycle)"
        note = "needs exactly two views with a cycle" if count > 2 else ""
        self.record(StepRecord("link", key, "skipped", note=note))

    def sprites(self, view: str, progress: Progress | None) -> str:
        """The view's sprites; the note says when the photo is missing (silhouettes)."""
        sprites = build_sprites(self.project, view, progress=progress)
        self.report.sprites[view] = sprites
        return "no photo found: silhouettes of the masks" if sprites.source == "silhouette" else ""


def _planned_steps(
    project: Project, views: list[str], steps: set[str], sprites: bool, keys: list[str] | None
) -> int:
    """How many steps a run has, for the progress total (refined once cycles are known).

    A view's fits are guessed as its stored cycle's length (what a re-run fits), else as
    its usable snapshots, so the total seldom changes mid-run.
    """
    view_steps = len(steps & set(VIEW_STEPS))
    if keys is not None:
        return (view_steps + ("fit" in steps)) * len(keys) + ("link" in steps)
    fits = sum(
        len(project.cycles[v].order)
        if v in project.cycles
        else len(project.snapshots_of(v, include_excluded=False))
        for v in views
    )
    return (view_steps + sprites) * len(views) + ("fit" in steps) * fits + ("link" in steps)

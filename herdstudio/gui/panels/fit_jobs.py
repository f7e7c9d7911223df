"""What the fit page's "Fit all" does, apart from the page: which snapshots it fits, and
what it says when done (the page runs it in the JobRunner and pushes the edit)."""

from __future__ import annotations

from dataclasses import dataclass

from herdstudio.core import pipeline
from herdstudio.core.pipeline import PipelineReport
from herdstudio.core.project.model import Progress, Project


@dataclass(frozen=True)
class FitAllPlan:
    """The snapshots to fit (``todo``) and the hand-corrected ones (``manual``)."""

    project: Project
    todo: list[str]
    manual: list[str]
    manual_too: bool

    @property
    def kept(self) -> str:
        """The words about the hand-corrected fits that stay."""
        if self.manual_too or not self.manual:
            return ""
        return f" Kept {len(self.manual)} hand-corrected fit(s)."

    def work(self, progress: Progress) -> PipelineReport:
        """The job: fit ``todo`` on the detached ``project`` (one pipeline report)."""
        return pipeline.ensure(
            self.project, ("fit",), keys=self.todo, hand_kept=self.manual_too, progress=progress
        )

    def words(self, fitted: list[str]) -> str:
        """What Fit all says once ``fitted`` were fitted."""
        replaced = sum(sid in self.manual for sid in fitted)
        note = f" Replaced {replaced} hand-corrected fit(s) (Ctrl+Z undoes)." if replaced else ""
        return f"Fitted {len(fitted)} snapshots.{note}{self.kept}"


def plan_fit_all(project: Project, order: list[str], *, manual_too: bool) -> FitAllPlan:
    """Every usable snapshot of ``order`` without an up-to-date fit (hand-corrected ones
    only with ``manual_too``), on ``project`` (a detached copy)."""
    usable = [s for s in order if not project.snapshots[s].excluded]
    entries = pipeline.status(project, ["fit"], keys=usable)
    manual = [e.key for e in entries if e.state == "hand-kept"]
    todo = [e.key for e in entries if e.needed or (manual_too and e.state == "hand-kept")]
    return FitAllPlan(project, todo, manual, manual_too)

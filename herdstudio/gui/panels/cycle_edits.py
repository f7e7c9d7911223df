"""Ordering a view, and the user's hand edits of its cycle, as undoable session edits.

``recompute`` runs the core's ordering (``core.ordering``) in the JobRunner. A hand edit
of the cycle strip — reorder, leave a snapshot out, bring one back in — pins the new
order (``OrderingConstraints.pinned``, which the optimizer respects) and shows it at
once with its exact cost (``core.order.pinned.score_order``: Eq. 2-5 of that very order,
no optimizer round trip), so moving an extreme never fails and the cycle is never left
unsaveable. Only when the stored distances are out of date is the order shown as a stale
cycle first and scored in the background, the result replacing the interim one *in the
same undo step* (the two edits share a merge id), so one Ctrl+Z undoes the whole edit.
A recompute that fails leaves the previous cycle in place.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

from PySide6.QtCore import QObject, Signal

from herdstudio.core.errors import OrderingError
from herdstudio.core.order import pinned
from herdstudio.core.order.path.cost import min_length
from herdstudio.core.pipeline import PipelineReport, Step, commit, ensure, usable_distances
from herdstudio.core.project.edit import Edit
from herdstudio.core.project.model import (
    Cycle,
    CycleKind,
    Distances,
    Progress,
    Project,
    Snapshot,
)
from herdstudio.gui.panels.background import detached
from herdstudio.gui.panels.graph_facts import FactsCache, GraphFacts, graph_facts
from herdstudio.gui.session import DELETE, Session
from herdstudio.gui.workers import JobRunner

STALE = "stale: not scored yet"
"""The ``inputs`` of a hand-made cycle waiting for its distances: never fresh, saves fine."""


def job_name(view_id: str) -> str:
    """The JobRunner name of a view's ordering (a new one cancels the running one)."""
    return f"order {view_id}"


def recompute_job(
    project: Project, view_id: str, *, with_heading: bool = True
) -> Callable[[Progress], PipelineReport]:
    """A job on a detached project: the view's heading (``with_heading``) and distances
    where stale, then its cycle afresh, as one pipeline report whose edit is pushed."""
    steps: tuple[Step, ...] = ("distances", "cycle")
    if with_heading:
        steps = ("heading", *steps)

    def work(progress: Progress) -> PipelineReport:
        return ensure(project, steps, views=[view_id], force={"cycle"}, progress=progress)

    return work


class CycleEditor(QObject):
    """Recompute a view's cycle, or edit it by hand; reports problems via ``message``."""

    message = Signal(str)

    def __init__(
        self,
        session: Session,
        runner: JobRunner,
        parent: QObject | None = None,
        *,
        facts: FactsCache | None = None,
    ) -> None:
        super().__init__(parent)
        self.session = session
        self.runner = runner
        self.facts = facts if facts is not None else FactsCache()
        """The graph's facts; a recompute hands over those of the project its edit makes."""
        self.own_pins = dict(session.project.constraints)
        """The constraints the project came with (an example's pin): Unpin goes back to them."""
        session.project_replaced.connect(
            lambda: setattr(self, "own_pins", dict(session.project.constraints))
        )

    def recompute(self, view: str) -> None:
        """Order the view in the background; the result is one undoable edit."""
        project = detached(self.session.project)
        job = recompute_job(project, view)

        def work(progress: Progress) -> tuple[PipelineReport, GraphFacts | None]:
            report = job(progress)
            if report.edit is None:
                return report, None
            after = project.detached()
            Edit(report.edit.text, report.edit.changes).apply(after)
            return report, graph_facts(after, view)

        def done(result: tuple[PipelineReport, GraphFacts | None]) -> None:
            report, facts = result
            if report.edit is not None:
                if facts is not None:
                    self.facts.put(view, facts)
                self.session.edit(f"Order the snapshots of {view}", report.edit.changes)

        self.runner.run(job_name(view), work, done)

    def reorder(self, view: str, order: tuple[str, ...]) -> None:
        """Make ``order`` the cycle and pin it, so that a recompute keeps it."""
        cycle = self.session.project.cycles.get(view)
        if cycle is not None and tuple(order) != cycle.order:
            self._set_order(view, cycle, tuple(order), {}, "Reorder the cycle")

    def leave_out(self, view: str, snapshot_id: str) -> None:
        """Take a snapshot out of the cycle and exclude it from the ordering."""
        project = self.session.project
        cycle = project.cycles.get(view)
        if cycle is None or snapshot_id not in cycle.order:
            return
        order = tuple(s for s in cycle.order if s != snapshot_id)
        snapshot = dataclasses.replace(project.snapshots[snapshot_id], excluded=True)
        self._set_order(view, cycle, order, {snapshot_id: snapshot}, f"Leave out {snapshot_id}")

    def bring_in(self, view: str, snapshot_id: str, gap: int) -> None:
        """Put a left-out snapshot into the cycle at position ``gap``."""
        project = self.session.project
        cycle = project.cycles.get(view)
        if cycle is None or snapshot_id in cycle.order:
            return
        order = list(cycle.order)
        order.insert(min(max(gap, 0), len(order)), snapshot_id)
        snapshot = dataclasses.replace(project.snapshots[snapshot_id], excluded=False)
        self._set_order(
            view, cycle, tuple(order), {snapshot_id: snapshot}, f"Bring in {snapshot_id}"
        )

    def unpin(self, view: str) -> None:
        """Forget the hand-made order and forced extremes of the view: back to the pins the
        project came with (then, pressed again, to none)."""
        current, own = self.session.project.constraints.get(view), self.own_pins.get(view)
        if current is None:
            return
        back = own if own is not None and own != current else DELETE
        self.session.edit(f"Unpin the order of {view}", [("constraints", view, back)])
        if back is not DELETE:
            self.message.emit(
                f"Hand-made order of {view} unpinned; the project's own pin "
                f"({', '.join(own.pinned) or 'extremes'}) stays. Unpin again to drop it too."
            )

    def _set_order(
        self,
        view: str,
        cycle: Cycle,
        order: tuple[str, ...],
        snapshots: dict[str, Snapshot],
        text: str,
    ) -> None:
        """Pin ``order`` and score it exactly at once (``core.order.pinned``).

        When the stored distances are out of date, the order is shown at once as a stale
        cycle (saved as stale, never invalid) and scored in the background.
        """
        minimum = min_length(cycle.kind)
        if len(order) < minimum:
            self.message.emit(f"A {cycle.kind} cycle needs at least {minimum} snapshots.")
            return
        project = self.session.project
        constraints = pinned.pinned_constraints(project.constraints.get(view), order, cycle.kind)
        changes = [("snapshots", sid, snap) for sid, snap in snapshots.items()]
        changes.append(("constraints", view, constraints))
        probe = _applied(project, changes)
        try:
            distances = usable_distances(probe, view)
            scored = pinned.score_order(probe, view, order, cycle.kind, distances=distances)
        except OrderingError:
            scored = None
        if scored is not None:
            self.session.edit(text, [*changes, ("cycles", view, scored)])
            return
        changes.append(("distances", view, project.distances.get(view, DELETE)))
        interim = dataclasses.replace(
            cycle,
            order=order,
            cost=math.nan,
            terms={},
            outliers=tuple(s for s in cycle.outliers if s not in order),
            extremes=(order[0], order[-1]) if cycle.kind == "half" else cycle.extremes,
            inputs=STALE,
        )
        merge_id = self.session.merge_id()
        self._score(probe, view, order, cycle.kind, (text, merge_id, changes))  # "Scoring…"
        self.session.edit(text, [*changes, ("cycles", view, interim)], merge_id=merge_id)

    def _score(
        self,
        project: Project,
        view: str,
        order: tuple[str, ...],
        kind: CycleKind,
        edit: tuple[str, int, list],
    ) -> None:
        """Compute the distances, score the order; merge the result into the hand edit.

        ``project`` is a detached copy with the edit made; ``edit`` is its text, merge id
        and changes (the result replaces the interim cycle in the same undo step).
        """
        text, merge_id, changes = edit
        constraints = project.constraints[view]

        def work(progress: Progress) -> tuple[Distances, Cycle]:
            commit(project, ensure(project, ("distances",), views=[view], progress=progress))
            distances = project.distances[view]
            return distances, pinned.score_order(project, view, order, kind, distances=distances)

        def done(result: tuple[Distances, Cycle]) -> None:
            if self.session.project.constraints.get(view) is not constraints:
                return  # edited again meanwhile: that edit scores itself
            distances, cycle = result
            final = [*changes[:-1], ("distances", view, distances), ("cycles", view, cycle)]
            self.session.edit(text, final, merge_id=merge_id)

        self.runner.run(job_name(view), work, done)


def _applied(project: Project, changes: list) -> Project:
    """A detached copy of ``project`` with ``changes`` made (to score an edit before it)."""
    probe = detached(project)
    for field, key, value in changes:
        getattr(probe, field)[key] = value
    return probe

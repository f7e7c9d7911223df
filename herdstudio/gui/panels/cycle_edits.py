"""Ordering a view, and the user's hand edits of its cycle, as undoable session edits.

``recompute`` runs the core's ordering (``core.ordering``) in the JobRunner. A hand edit
of the cycle strip — reorder, leave a snapshot out, bring one back in — pins the new
order (``OrderingConstraints.pinned``, which the optimizer respects) and shows it at
once; the core then scores the pinned order in the background (``compute_cycle`` under
that pin), and its cycle, cost and terms replace the interim one *in the same undo step*
(the two edits share a merge id), so one Ctrl+Z undoes the whole hand edit.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable

from PySide6.QtCore import QObject, Signal

from herdstudio.core.order import ordering
from herdstudio.core.pipeline import ensure, status
from herdstudio.core.pose import heading
from herdstudio.core.progress import span
from herdstudio.core.project.model import (
    Cycle,
    OrderingConstraints,
    Progress,
    Project,
    Snapshot,
)
from herdstudio.gui.panels.background import detached
from herdstudio.gui.session import DELETE, Session
from herdstudio.gui.workers import JobRunner

MERGE_IDS = itertools.count(7500)
"""Each hand edit gets its own merge id, shared with the scoring that completes it."""


def job_name(view_id: str) -> str:
    """The JobRunner name of a view's ordering (a new one cancels the running one)."""
    return f"order {view_id}"


def recompute_job(
    project: Project, view_id: str, *, with_heading: bool = True
) -> Callable[[Progress], tuple]:
    """A job: the view's heading (``with_heading``) and distances (if stale) then its
    cycle, on a detached project; also returns the heading estimate and the snapshots it
    flips (or None, {})."""

    def work(progress: Progress) -> tuple:
        estimate, flips = None, {}
        if with_heading and any(s.needed for s in status(project, ("heading",), keys=[view_id])):
            previous = project.headings.get(view_id)
            estimate = heading.compute_heading(
                project, view_id, progress=span(progress, 0, 300, 1000)
            )
            flips = heading.heading_flips(project, estimate, previous)
            project.snapshots.update(flips)  # the detached copy's own dict
        ensure(project, ("distances",), views=[view_id], progress=span(progress, 300, 900, 1000))
        cycle = ordering.compute_cycle(project, view_id, progress=span(progress, 900, 1000, 1000))
        return project.distances[view_id], cycle, estimate, flips

    return work


class CycleEditor(QObject):
    """Recompute a view's cycle, or edit it by hand; reports problems via ``message``."""

    message = Signal(str)

    def __init__(self, session: Session, runner: JobRunner, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.session = session
        self.runner = runner

    def recompute(self, view: str) -> None:
        """Order the view in the background; the result is one undoable edit."""
        work = recompute_job(detached(self.session.project), view)

        def done(result: tuple) -> None:
            distances, cycle, estimate, flips = result
            if estimate is not None:  # a derived result, like the fingerprints it matches
                self.session.project.headings[view] = estimate
            changes = [("snapshots", sid, snap) for sid, snap in flips.items()]
            if self.session.project.distances.get(view) is not distances:
                changes.append(("distances", view, distances))
            changes.append(("cycles", view, cycle))
            self.session.edit(f"Order the snapshots of {view}", changes)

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
        """Forget the hand-made order and forced extremes of the view."""
        if view in self.session.project.constraints:
            self.session.edit(f"Unpin the order of {view}", [("constraints", view, DELETE)])

    def _set_order(
        self,
        view: str,
        cycle: Cycle,
        order: tuple[str, ...],
        snapshots: dict[str, Snapshot],
        text: str,
    ) -> None:
        """Show the pinned order now (cost unknown), then let the core score it."""
        minimum = 2 if cycle.kind == "half" else 3
        if len(order) < minimum:
            self.message.emit(f"A {cycle.kind} cycle needs at least {minimum} snapshots.")
            return
        project = self.session.project
        old = project.constraints.get(view) or OrderingConstraints()
        extremes = (order[0], order[-1]) if cycle.kind == "half" else old.extremes
        if extremes is not None and not set(extremes) <= set(order):
            extremes = None
        constraints = dataclasses.replace(old, pinned=order, extremes=extremes)
        interim = dataclasses.replace(
            cycle,
            order=order,
            cost=math.nan,
            terms={},
            outliers=tuple(s for s in cycle.outliers if s not in order),
            extremes=extremes or cycle.extremes,
            inputs="",
        )
        distances = project.distances.get(view, DELETE)
        changes = [("snapshots", sid, snap) for sid, snap in snapshots.items()]
        changes += [("constraints", view, constraints), ("distances", view, distances)]
        changes.append(("cycles", view, interim))
        merge_id = next(MERGE_IDS)
        self.session.edit(text, changes, merge_id=merge_id)
        self._score(view, text, merge_id, changes)

    def _score(self, view: str, text: str, merge_id: int, changes: list) -> None:
        """Score the pinned order with the core; merge the result into the hand edit."""
        constraints = self.session.project.constraints[view]
        work = recompute_job(detached(self.session.project), view, with_heading=False)

        def done(result: tuple) -> None:
            if self.session.project.constraints.get(view) is not constraints:
                return  # edited again meanwhile: that edit scores itself
            distances, cycle = result[:2]
            final = [c for c in changes if c[0] not in ("distances", "cycles")]
            final += [("distances", view, distances), ("cycles", view, cycle)]
            self.session.edit(text, final, merge_id=merge_id)
            added = len(cycle.order) - len(constraints.pinned)
            if added > 0:
                self.message.emit(
                    f"The optimizer put {added} more snapshot(s) between the pinned ones."
                )

        self.runner.run(job_name(view), work, done)

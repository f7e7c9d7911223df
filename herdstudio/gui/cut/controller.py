"""What the cut panel's gestures do: each one is one undoable step on the draft or project.

A rectangle or a GrabCut-label stroke pushes a pending draft and starts the core's
``herd_cut`` (the view's accepted snapshots are background and prior unless
``herd_aware`` is off) in the ``JobRunner``; its result completes that same undo step. Brush, eraser
and polygon edit the draft's mask at once (and are replayed over every later GrabCut
result, so a refine never throws a hand correction away). Accept turns the draft into a
snapshot, with the rectangle its last GrabCut ran in (``Snapshot.cut_rect``; an "edit
again" saved without a new cut keeps the old one) — adding the snapshot and clearing the
draft is one step, so undo brings the draft back.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

import numpy as np
from PySide6.QtCore import QObject, Signal

from herdstudio.core.cut.accept import FlagMemo, cut_flags, describe_flags, members_of
from herdstudio.core.cut.cleanup import crop_to_mask
from herdstudio.core.cut.hand_edits import apply_edit, clip_box
from herdstudio.core.cut.herd import HerdOptions, Member, herd_cut
from herdstudio.core.cut.proposals import box_iou, propose_boxes
from herdstudio.core.cut.snapping import outline, snap_lasso, snap_stroke
from herdstudio.core.cut.together import ALL_TOO, cut_all, cut_one
from herdstudio.gui.cut.draft import BBox, Draft, DraftModel
from herdstudio.gui.cut.herd import (
    apply_cut_all,
    cut_all_words,
    empty_words,
    free_indices,
    take_back,
    without_locked,
)
from herdstudio.gui.edits import add_snapshot, replace_mask
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner

log = logging.getLogger(__name__)

JOB = "grabcut"
EDIT_AGAIN_MARGIN = 0.10
"""A snapshot edited again is refined inside its bbox grown by this fraction per side."""


class CutController(QObject):
    """Turns gestures into draft/project edits and runs GrabCut off the GUI thread.

    ``image`` is a callable returning the current view's photo (or None). Signals:
    ``message(text)`` for the status line, ``cut_finished()`` when a proposal arrives.
    ``flag_memo`` judges the flags of the status line; the snapshot list shares it, so both
    apply ``accept.snapshot_flags`` to the same values and never disagree.
    """

    message = Signal(str)
    cut_finished = Signal()
    proposals_changed = Signal()

    def __init__(
        self,
        session: Session,
        runner: JobRunner,
        image: Callable[[], np.ndarray | None],
        parent: QObject | None = None,
    ) -> None:
        super().__init__(parent)
        self.session = session
        self.runner = runner
        self.drafts = DraftModel(self)
        self._image = image
        self.iterations = 5
        self.herd_aware = True
        self.proposals: list[BBox] = []
        self.dismissed: list[BBox] = []
        self.last_flags: tuple[str, ...] = ()
        self.flag_memo = FlagMemo()
        self.snap = False
        """Brush and eraser strokes snap to the photo's regions."""
        self.engine: Any = None
        """The cut engine (``engine_setting``): None is herd-aware GrabCut, else a model."""

    @property
    def draft(self) -> Draft | None:
        return self.drafts.draft

    def _push(self, text: str, new: Draft | None, merge_id: int = -1) -> None:
        """Make ``new`` the draft as one undo step; a job's result and the step that started
        it share ``merge_id``, so they are one step."""
        self.session.edit_outside(text, self.drafts.show, self.draft, new, merge_id=merge_id)

    def _push_job(self, text: str, new: Draft) -> None:
        """Push ``new`` (pending) and start GrabCut on it; its proposal completes this step."""
        merge_id = self.session.merge_id()
        self._push(text, new, merge_id)
        self._run(new, merge_id)

    def _size(self) -> tuple[int, int]:
        image = self._image()
        return (0, 0) if image is None else (image.shape[1], image.shape[0])

    # -- GrabCut ---------------------------------------------------------------------

    def start_rect(self, view_id: str, rect: BBox) -> None:
        """A new cut from a rectangle (replaces a draft in progress)."""
        old = self.draft
        keep = old.snapshot_id if old is not None and old.view == view_id else None
        draft = Draft(
            view=view_id, rect=tuple(int(v) for v in rect), snapshot_id=keep, pending=True
        )
        self._push_job("Cut rectangle", draft)

    def add_label_stroke(self, stroke: Any) -> bool:
        """Add a GrabCut hint stroke (sure/probable fg/bg) and refine; False if no cut."""
        old = self.draft
        if old is None:
            self.message.emit("Drag a rectangle around an animal first, then add strokes.")
            return False
        rect = old.rect or self._grown(old.bbox)
        new = old.evolve(rect=rect, strokes=(*old.strokes, ("label", stroke)), pending=True)
        self._push_job(f"Stroke: {stroke.label.replace('_', ' ')}", new)
        return True

    def rerun(self) -> None:
        """Run GrabCut again on the current draft (one more refine)."""
        old = self.draft
        if old is None or old.rect is None and old.bbox is None:
            self.message.emit("Nothing to re-run: drag a rectangle first.")
            return
        new = old.evolve(rect=old.rect or self._grown(old.bbox), pending=True)
        self._push_job("Re-run GrabCut", new)

    def cancel(self) -> None:
        """Stop a running GrabCut; the draft keeps its last proposal."""
        self.runner.cancel(JOB)

    def _grown(self, bbox: BBox | None) -> BBox | None:
        if bbox is None:
            return None
        x, y, w, h = bbox
        mx, my = w * EDIT_AGAIN_MARGIN, h * EDIT_AGAIN_MARGIN
        return clip_box(x - mx, y - my, x + w + mx, y + h + my, *self._size())

    def _members(self, view_id: str, exclude: str | None) -> list[Member]:
        return members_of(self.session.project, view_id, exclude=[exclude] if exclude else [])

    def _run(self, base: Draft, merge_id: int) -> None:
        image = self._image()
        if image is None or base.rect is None:
            return
        rect = base.rect
        labels = [payload for kind, payload in base.strokes if kind in ("label", "stroke")]
        previous = base.result
        iterations = self.iterations
        members = self._members(base.view, base.snapshot_id)
        options = HerdOptions() if self.herd_aware else HerdOptions(False, False, False)
        initial = None
        if previous is None and base.snapshot_id and base.mask is not None:
            initial = np.zeros(image.shape[:2], bool)  # "edit again" starts from its mask
            x, y, w, h = base.bbox
            initial[y : y + h, x : x + w] = base.mask

        if base.takes_back:
            options = ALL_TOO
        retake = self.herd_aware and previous is None and initial is None
        free = free_indices(self.session.project, base.view, base.snapshot_id) if retake else []

        engine = self.engine

        def work(progress: Callable[[int, int], None]) -> Any:
            if engine is not None:  # a model the user chose: its own cut, strokes as points
                cut = engine.cut(image, rect, members=members, strokes=labels, progress=progress)
                return cut, None
            if retake:
                return cut_one(
                    image,
                    rect,
                    members=members,
                    free=free,
                    strokes=labels,
                    iterations=iterations,
                    progress=progress,
                )
            cut = herd_cut(
                image,
                rect,
                members=members if self.herd_aware else (),
                strokes=labels,
                previous=previous,
                initial=initial,
                options=options,
                iterations=iterations,
                progress=progress,
            )
            return cut, None

        self.message.emit("GrabCut running…")
        self.runner.run(JOB, work, lambda out: self._on_result(base, merge_id, *out))

    def _on_result(self, base: Draft, merge_id: int, result: Any, joint: Any) -> None:
        if self.draft is not base:  # undone or superseded meanwhile: drop it
            return
        mask, bbox = np.asarray(result.mask, bool), tuple(int(v) for v in result.bbox)
        takes_back = base.takes_back or (joint is not None and joint.animals[0] is not None)
        if joint is not None and joint.animals[0] is not None:
            mask, bbox = joint.animals[0].mask, joint.animals[0].bbox
        elif base.takes_back:
            project, exclude = self.session.project, base.snapshot_id
            mask, bbox = without_locked(project, base.view, exclude, mask, bbox)
        size = self._size()
        for kind, payload in base.strokes:  # replay the hand edits over the new proposal
            if kind != "label":
                mask, bbox = apply_edit(mask, bbox, (kind, payload), size)
        self._push(
            "GrabCut proposal",
            base.evolve(mask=mask, bbox=bbox, result=result, pending=False, takes_back=takes_back),
            merge_id,
        )
        if not np.any(mask):  # nothing found: say why when locked cuts hold the animal
            self.last_flags = ()
            project, rect = self.session.project, result.state.rect
            self.message.emit(empty_words(project, base.view, base.snapshot_id, rect))
            self.cut_finished.emit()
            return
        shape = (size[1], size[0])
        herd = [s for s in self.session.project.snapshots_of(base.view) if s.id != base.snapshot_id]
        herd_fill = self.flag_memo.herd_fill(herd)
        rect = result.state.rect  # the rectangle as cut, as Accept stores it
        self.last_flags = cut_flags(mask, bbox, shape, rect=rect, herd_fill=herd_fill)
        note = f" Check it: {describe_flags(self.last_flags)}." if self.last_flags else ""
        if takes_back:
            note += " Earlier cuts had taken this animal: Accept takes its pixels back."
        self.message.emit(f"Proposal ready: refine with strokes, or press Enter to accept.{note}")
        self.cut_finished.emit()

    # -- hand edits --------------------------------------------------------------------

    def paint(self, view_id: str, stroke: Any, text: str) -> None:
        """A brush (label ``fg``) or eraser (``bg``) stroke: edits the mask at once; with
        ``snap`` on, grown to the photo's regions it covers (``snapping.snap_stroke``)."""
        old = self.draft if self.draft is not None else Draft(view=view_id)
        image = self._image()
        if self.snap and image is not None:
            points = outline(*snap_stroke(image, stroke))
            if len(points) >= 3:
                self._hand_edit(old, ("polygon", (points, stroke.label == "bg")), text)
                return
        self._hand_edit(old, ("stroke", stroke), text)

    def lasso(self, view_id: str, clicks_xy: np.ndarray, subtract: bool) -> None:
        """The clicks joined along the photo's edges (in the background), then a polygon."""
        image = self._image()
        if image is None:
            return

        def work(progress: Callable[[int, int], None]) -> Any:
            return snap_lasso(image, clicks_xy)

        self.runner.run("lasso", work, lambda path: self.polygon(view_id, path, subtract))

    def polygon(self, view_id: str, points_xy: np.ndarray, subtract: bool) -> None:
        """Add (or subtract) a polygon/lasso region to the mask."""
        old = self.draft if self.draft is not None else Draft(view=view_id)
        self._hand_edit(
            old, ("polygon", (points_xy, subtract)), "Polygon" + (" (cut away)" if subtract else "")
        )

    def _hand_edit(self, old: Draft, edit: tuple[str, Any], text: str) -> None:
        mask, bbox = apply_edit(old.mask, old.bbox, edit, self._size())
        self._push(text, old.evolve(mask=mask, bbox=bbox, strokes=(*old.strokes, edit)))

    # -- accept / discard / edit again --------------------------------------------------

    def accept(self) -> str | None:
        """Make the draft a snapshot (or update the one edited again); returns its id."""
        draft = self.draft
        if draft is None or not draft.has_mask:
            self.message.emit("Nothing to accept: the cut is empty.")
            return None
        mask, bbox = crop_to_mask(draft.mask, offset=draft.bbox[:2])
        rect = None if draft.result is None else draft.result.state.rect  # None: by hand
        hand = any(kind != "label" for kind, _ in draft.strokes)  # brush, eraser, lasso
        with self.session.macro("Accept cut"):
            if draft.snapshot_id and draft.snapshot_id in self.session.project.snapshots:
                snapshot_id = draft.snapshot_id
                replace_mask(self.session, snapshot_id, mask, bbox, cut_rect=rect, by_hand=hand)
            else:
                snapshot_id = add_snapshot(
                    self.session, draft.view, mask, bbox, cut_rect=rect, by_hand=hand
                )
            gave = take_back(self.session, draft.view, snapshot_id, (mask, bbox))
            self._push("Clear draft", None)
        self._drop_proposals_over(bbox)
        self.last_flags = self.snapshot_flags(snapshot_id)
        note = f" Check it: {describe_flags(self.last_flags)}." if self.last_flags else ""
        if gave:
            note += f" Taken back from {gave} (cut from a rectangle, not corrected by hand)."
        if self.session.project.snapshots[snapshot_id].by_hand:
            note += " Corrected by hand: locked, only your own strokes change it."
        self.message.emit(f"Snapshot {snapshot_id} saved in the project.{note}")
        return snapshot_id

    def snapshot_flags(self, snapshot_id: str) -> tuple[str, ...]:
        """An accepted snapshot's flags, as the snapshot list shows them."""
        project = self.session.project
        view = project.snapshots[snapshot_id].view
        height, width = self._size()[::-1]
        return self.flag_memo.flags(project.snapshots_of(view), (height, width))[snapshot_id]

    def discard(self) -> None:
        """Drop the draft (undoable)."""
        if self.draft is not None:
            self.runner.cancel(JOB)
            self._push("Discard cut", None)

    def edit_again(self, snapshot_id: str) -> None:
        """Load an accepted snapshot's mask into the draft to refine it."""
        snapshot = self.session.project.snapshots.get(snapshot_id)
        if snapshot is None:
            return
        draft = Draft(
            view=snapshot.view, mask=snapshot.mask, bbox=snapshot.bbox, snapshot_id=snapshot_id
        )
        self._push(f"Edit {snapshot.name or snapshot_id} again", draft)
        self.message.emit(
            f"Editing {snapshot.name or snapshot_id}: strokes refine from its own mask; "
            "Enter saves it back."
        )

    # -- cut all boxes -----------------------------------------------------------------

    def _boxes(self) -> list[BBox]:
        """The proposals (grown as ``cut_proposal`` grows them) and the draft's rectangle."""
        boxes = [self._proposal_rect(p) for p in self.proposals]
        draft = self.draft
        if draft is not None and draft.rect is not None and not draft.snapshot_id:
            boxes.append(draft.rect)
        return boxes

    def cut_all_boxes(self, view_id: str) -> bool:
        """Cut every known box together in the background (``together.cut_all``): each
        animal becomes a snapshot, unlocked cuts give back what they took, one undo step."""
        image, boxes = self._image(), self._boxes()
        if image is None or not boxes:
            self.message.emit("No boxes to cut: drag a rectangle or press Find similar first.")
            return False
        snapshots = [s for s in self.session.project.snapshots_of(view_id) if s.mask.any()]
        members = [Member(s.mask, s.bbox) for s in snapshots]
        free = free_indices(self.session.project, view_id, None)
        iterations = self.iterations

        def work(progress: Callable[[int, int], None]) -> Any:
            return cut_all(
                image, boxes, members=members, free=free, iterations=iterations, progress=progress
            )

        self.message.emit(f"Cutting {len(boxes)} boxes together…")
        self.runner.run(
            JOB, work, lambda joint: self._on_all(view_id, snapshots, boxes, joint, free)
        )
        return True

    def _on_all(
        self, view_id: str, snapshots: list, boxes: list[BBox], joint: Any, free: list[int]
    ) -> None:
        """Add the animals as snapshots and apply the take-backs, as one undo step."""
        now = [s for s in self.session.project.snapshots_of(view_id) if s.mask.any()]
        if len(now) != len(snapshots) or any(
            a is not b for a, b in zip(now, snapshots, strict=True)
        ):
            self.message.emit("The view changed while cutting: press Cut all boxes again.")
            return
        found = [(b, p) for b, p in zip(boxes, joint.animals, strict=True) if p is not None]
        if not found:
            self.message.emit(cut_all_words(snapshots, boxes, joint, free))
            return
        with self.session.macro(f"Cut all boxes ({len(found)})"):
            apply_cut_all(self.session, view_id, snapshots, found, joint)
            if self.draft is not None and not self.draft.snapshot_id:
                self._push("Clear draft", None)
        self.proposals = []
        self.proposals_changed.emit()
        self.message.emit(cut_all_words(snapshots, boxes, joint, free))

    # -- proposals ---------------------------------------------------------------------

    def find_similar(self, view_id: str) -> bool:
        """Propose boxes for the animals not cut yet (in the background); False if none cut."""
        image = self._image()
        members = self._members(view_id, None)
        if image is None or not members:
            self.message.emit("Cut and accept one animal first; Find similar then proposes more.")
            return False
        dismissed = list(self.dismissed)

        def work(progress: Callable[[int, int], None]) -> Any:
            return propose_boxes(image, members, dismissed=dismissed, progress=progress)

        self.message.emit("Looking for similar animals…")
        self.runner.run("propose", work, self._on_proposals)
        return True

    def _on_proposals(self, found: Any) -> None:
        self.proposals = [p.bbox for p in found]
        self.proposals_changed.emit()
        self.message.emit(
            f"{len(self.proposals)} proposal(s): click one (or Tab to it, Enter) to cut it, "
            "Delete dismisses it."
            if self.proposals
            else "No similar animal found: drag rectangles around the others."
        )

    def cut_proposal(self, view_id: str, index: int) -> None:
        """Cut the animal in proposal ``index`` (its box grown a little)."""
        rect = self._proposal_rect(self.proposals.pop(index))
        self.proposals_changed.emit()
        self.start_rect(view_id, rect)

    def _proposal_rect(self, box: BBox) -> BBox:
        """A proposal's box grown a little (5%, at least 4 px a side) and clipped."""
        x, y, w, h = box
        mx, my = max(4, round(0.05 * w)), max(4, round(0.05 * h))
        return clip_box(x - mx, y - my, x + w + mx, y + h + my, *self._size())

    def dismiss_proposal(self, index: int) -> None:
        """Drop proposal ``index``; it is not proposed again in this session."""
        self.dismissed.append(self.proposals.pop(index))
        self.proposals_changed.emit()
        self.message.emit(f"Proposal dismissed; {len(self.proposals)} left.")

    def clear_proposals(self) -> None:
        """Forget the proposals and dismissals (another view or photo)."""
        self.dismissed = []
        if self.proposals:
            self.proposals = []
            self.proposals_changed.emit()

    def _drop_proposals_over(self, bbox: BBox) -> None:
        kept = [p for p in self.proposals if box_iou(p, bbox) < 0.3]
        if len(kept) != len(self.proposals):
            self.proposals = kept
            self.proposals_changed.emit()

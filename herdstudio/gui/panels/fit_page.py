"""The fit page of the skeleton panel: each snapshot's fitted skeleton, corrected by hand.

Fitting is the core's (``core.posing.compute_fit``, run in the JobRunner); so is the
link between two views (``link_step.compute_link``). By hand the user drags a bone to turn
it (the fit becomes ``manual``), locks joints, and refits the unlocked rest from the
current pose. Each of those is one undoable session edit.
"""

from __future__ import annotations

import dataclasses

from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtGui import QAction
from PySide6.QtWidgets import (
    QComboBox,
    QHBoxLayout,
    QLabel,
    QMenu,
    QSizePolicy,
    QSplitter,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from herdstudio.core.errors import HerdstudioError
from herdstudio.core.pipeline import PipelineReport
from herdstudio.core.pose import hand_edits, link_step, posing
from herdstudio.core.pose.kinematics import Placement, Pose
from herdstudio.core.pose.linking_cost import pick_shift
from herdstudio.core.project.model import Fit, Progress
from herdstudio.gui.panels.background import detached
from herdstudio.gui.panels.cycle_strip import ThumbStrip
from herdstudio.gui.panels.deferred import DeferredRefresh, EditRefresh
from herdstudio.gui.panels.fit_actions import ask_replace_hand_fit, make_actions, tool_button
from herdstudio.gui.panels.fit_jobs import plan_fit_all
from herdstudio.gui.panels.fit_view import FitCanvas, crop_box, mask_tint
from herdstudio.gui.panels.link_plot import LinkPlot
from herdstudio.gui.panels.thumbnails import (
    Thumbnails,
    feed,
    load_photo_in_background,
    photo_expected,
    view_photo,
)
from herdstudio.gui.session import Session
from herdstudio.gui.view_box import refill_view_box
from herdstudio.gui.workers import JobRunner

WATCHED = ("views", "snapshots", "cycles", "fits", "link")
FIT_ALL_JOB, LINK_JOB = "fit all", "link views"


LOCKED_STYLE = "QToolButton:checked { background: #eb5050; color: white; font-weight: bold; }"
"""A locked joint's Lock button stands out (pressed, red like its dot on the skeleton)."""


class FitPage(QWidget):
    """Snapshot strip, the fit canvas with its tools, and the link plot."""

    snapshot_shown = Signal(str)
    message = Signal(str)
    """A status line for the window's status bar (also shown on the page)."""

    def __init__(self, session: Session, runner: JobRunner, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.session = session
        self.runner = runner
        self.snapshot_id: str | None = None
        self.selected_joint: str | None = None
        self.preview_iou: float | None = None
        self.thumbnails = Thumbnails(56)
        self.view_box = QComboBox()
        self.canvas = FitCanvas()
        self.strip = ThumbStrip(reorderable=False, icon=56)
        self.actions_by_name: dict[str, QAction] = {}
        self._make_actions()
        self.fit_button = self._tool_button("fit")
        self.fit_all_button = self._tool_button("fit_all")
        menu = QMenu(self.fit_all_button)
        menu.addAction(self.actions_by_name["fit_all_manual"])
        self.fit_all_button.setMenu(menu)
        self.fit_all_button.setPopupMode(QToolButton.ToolButtonPopupMode.MenuButtonPopup)
        self.lock_button = self._tool_button("lock")
        self.lock_button.setStyleSheet(LOCKED_STYLE)
        self.refit_button = self._tool_button("refit")
        self.link_button = self._tool_button("link")
        self.iou_label = QLabel()
        self.iou_label.setStyleSheet("font-size: 16px; font-weight: bold;")
        self.status = QLabel()
        self.status.setWordWrap(True)
        self.link_plot = LinkPlot()
        self.link_plot.shift_picked.connect(self.pick_link_shift)
        self._iou_timer = QTimer(self)
        self._iou_timer.setSingleShot(True)
        self._iou_timer.setInterval(40)
        self._iou_timer.timeout.connect(self._update_preview_iou)
        self._pending_pose: Pose | None = None
        self._pending_joint: str | None = None
        self._without_photo = False
        """The crop shown is the mask alone: the photo was not loaded yet."""
        self._build()
        self._connect()
        self.refresh()

    def _build(self) -> None:
        bar = QHBoxLayout()
        bar.addWidget(QLabel("View"))
        bar.addWidget(self.view_box)
        for button in (self.fit_button, self.fit_all_button, self.lock_button, self.refit_button):
            bar.addWidget(button)
        hint = QLabel("Drag a bone to turn it · click a bone to pick its joint · L locks it")
        hint.setObjectName("hint")
        hint.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        bar.addWidget(hint)
        bar.addStretch(1)
        bar.addWidget(self.iou_label)
        side = QVBoxLayout()
        side.addWidget(self.link_button)
        side.addWidget(self.link_plot, 1)
        side_widget = QWidget()
        side_widget.setLayout(side)
        self.link_side = side_widget
        splitter = QSplitter()
        splitter.addWidget(self.canvas)
        splitter.addWidget(side_widget)
        splitter.setStretchFactor(0, 1)
        splitter.setSizes([900, 320])
        layout = QVBoxLayout(self)
        layout.addLayout(bar)
        layout.addWidget(splitter, 1)
        layout.addWidget(self.status)
        layout.addWidget(self.strip)

    def _connect(self) -> None:
        self._deferred = DeferredRefresh(
            self, lambda full: self.refresh() if full else self._refresh_view()
        )
        EditRefresh(self.session, self._deferred, WATCHED)
        self.session.project_replaced.connect(self._on_replaced)
        feed().ready.connect(self._on_photo)
        self.view_box.currentIndexChanged.connect(lambda _i: self._refresh_view())
        self.strip.currentItemChanged.connect(self._on_strip_current)
        self.canvas.pose_dragged.connect(self.set_pose)
        self.canvas.drag_cancelled.connect(self._on_drag_cancelled)
        self.canvas.pose_previewed.connect(self._on_preview)
        self.canvas.joint_clicked.connect(self.select_joint)

    def _make_actions(self) -> None:
        """One QAction per command (``fit_actions``): labels may change, shortcuts stay."""
        slots = {
            "fit": self._fit_clicked,
            "fit_all": lambda: self.fit_all(),
            "fit_all_manual": lambda: self.fit_all(manual_too=True),
            "lock": self.toggle_lock,
            "refit": lambda: self.refit(from_current=True),
            "link": self.link_views,
        }
        self.actions_by_name = make_actions(self, slots)

    def _tool_button(self, name: str) -> QToolButton:
        return tool_button(self.actions_by_name[name])

    def _say(self, text: str) -> None:
        """Show a status line on the page and in the window's status bar."""
        self.status.setText(text)
        self.message.emit(text)

    # -- reading the model ------------------------------------------------------------

    @property
    def view_id(self) -> str | None:
        return self.view_box.currentData()

    def refresh(self) -> None:
        """Rebuild from the project (after open, or when views change)."""
        refill_view_box(self.view_box, self.session.project)
        self._refresh_view()

    def snapshot_order(self) -> list[str]:
        """The view's snapshots: in cycle order when there is a cycle."""
        project, view = self.session.project, self.view_id
        if view is None:
            return []
        cycle = project.cycles.get(view)
        ids = [s for s in cycle.order if s in project.snapshots] if cycle else []
        return ids + [s.id for s in project.snapshots_of(view) if s.id not in ids]

    def _refresh_view(self) -> None:
        project = self.session.project
        ids = self.snapshot_order()
        entries = []
        for sid in ids:
            fit = project.fits.get(sid)
            caption = "—" if fit is None else f"{'✎ ' if fit.manual else ''}{fit.iou:.2f}"
            snapshot = project.snapshots[sid]
            entries.append((sid, caption, self.thumbnails.get(project, sid), snapshot.name or sid))
        self.strip.set_items(entries)
        if self.snapshot_id not in ids:
            self.snapshot_id = ids[0] if ids else None
        self._select_in_strip()
        self._show_snapshot()
        self.link_plot.show_link(project.link)
        with_cycles = [v for v in project.views if v in project.cycles]
        self.actions_by_name["link"].setEnabled(len(with_cycles) == 2)
        self.link_side.setVisible(len(project.views) >= 2)
        for name in ("fit_all", "fit_all_manual"):
            self.actions_by_name[name].setEnabled(bool(ids))

    def _select_in_strip(self) -> None:
        self.strip.blockSignals(True)
        for row in range(self.strip.count()):
            if self.strip.item(row).data(Qt.ItemDataRole.UserRole) == self.snapshot_id:
                self.strip.setCurrentRow(row)
        self.strip.blockSignals(False)

    def _show_snapshot(self) -> None:
        project, sid = self.session.project, self.snapshot_id
        snapshot = project.snapshots.get(sid) if sid else None
        has = snapshot is not None
        for name in ("fit", "lock", "refit"):
            self.actions_by_name[name].setEnabled(has)
        if snapshot is None:
            self.canvas.show_crop(None, None, (0, 0))
            self.canvas.show_skeleton(None, "side", None, None)
            self.iou_label.setText("")
            return
        waited = self._without_photo
        self._without_photo = photo_expected(project, snapshot.view) or (
            load_photo_in_background(self.runner, project, snapshot.view)
        )  # the crop is shown without the photo until it arrives (``_on_photo``)
        photo = None if self._without_photo else view_photo(project, snapshot.view)
        shape = (
            photo.shape
            if photo is not None
            else (snapshot.bbox[1] + snapshot.bbox[3], snapshot.bbox[0] + snapshot.bbox[2])
        )
        x0, y0, x1, y1 = crop_box(snapshot.bbox, shape)
        new_crop = self.canvas.origin != (x0, y0) or self.canvas.image_size() != (x1 - x0, y1 - y0)
        self.canvas.origin = (x0, y0)
        crop = photo[y0:y1, x0:x1] if photo is not None else None
        at = (snapshot.bbox[0] - x0, snapshot.bbox[1] - y0)
        self.canvas.show_crop(crop, mask_tint(snapshot.mask), at)
        fit = project.fits.get(sid)
        self._show_fit(fit)
        if new_crop or (waited and photo is not None):  # the photo has just arrived: frame it
            self.canvas.fit_to_window()
        self.snapshot_shown.emit(sid)

    def _show_fit(self, fit: Fit | None) -> None:
        project = self.session.project
        self._show_lock(fit)
        self.actions_by_name["refit"].setEnabled(fit is not None)
        if fit is None:
            self.canvas.show_skeleton(None, "side", None, None)
            self.iou_label.setText("not fitted")
            return
        try:
            template = posing.view_template(project, self.view_id)
        except HerdstudioError as error:
            self._say(str(error))
            return
        axis = project.views[self.view_id].axis
        placement = Placement.from_dict(fit.placement)
        self.canvas.selected = self.selected_joint
        self.canvas.show_skeleton(template, axis, fit.pose, placement, frozenset(fit.locked))
        manual = " (by hand)" if fit.manual else ""
        self.iou_label.setText(f"IoU {fit.iou:.3f}{manual}")

    # -- edits ------------------------------------------------------------------------

    def select_snapshot(self, snapshot_id: str) -> None:
        """Show a snapshot (switching view if needed)."""
        snapshot = self.session.project.snapshots.get(snapshot_id)
        if snapshot is None:
            return
        if snapshot.view != self.view_id:
            self.view_box.setCurrentIndex(self.view_box.findData(snapshot.view))
        self.snapshot_id = snapshot_id
        self._select_in_strip()
        self._show_snapshot()

    def select_joint(self, name: str) -> None:
        """Make ``name`` the joint the Lock button acts on."""
        self.selected_joint = name
        self._show_fit(self.session.project.fits.get(self.snapshot_id or ""))

    def _show_lock(self, fit: Fit | None) -> None:
        """The Lock button says (and shows, pressed) whether the selected joint is locked."""
        name, lock = self.selected_joint, self.actions_by_name["lock"]
        locked = bool(fit and name in fit.locked)
        lock.setChecked(locked)
        if name is not None:  # the action keeps its shortcut (L)
            lock.setText(f"🔒 {name} locked" if locked else f"Lock {name}")
            verb = "Unlock" if locked else "Lock"
            lock.setToolTip(f"{verb} {name}: locked joints keep their angle in a refit (L)")

    def set_pose(self, joint: str, pose: Pose) -> None:
        """Commit a hand-turned joint: the fit becomes manual, the joint locked, IoU new."""
        sid = self.snapshot_id
        fit = self.session.project.fits.get(sid or "")
        if fit is None:
            return
        self._iou_timer.stop()
        new = hand_edits.set_joint_rotation(self.session.project, fit, joint, pose[joint])
        self.selected_joint = joint
        self.session.edit(f"Turn {joint} of {sid}", [("fits", sid, new)])

    def toggle_lock(self) -> None:
        """Lock or unlock the selected joint of the shown fit."""
        sid, joint = self.snapshot_id, self.selected_joint
        fit = self.session.project.fits.get(sid or "")
        if fit is None or joint is None:
            self.actions_by_name["lock"].setChecked(False)
            self._say("Click a bone first to choose the joint to lock.")
            return
        locked = set(fit.locked) ^ {joint}
        verb = "Lock" if joint in locked else "Unlock"
        new = dataclasses.replace(fit, locked=tuple(sorted(locked)))
        self.session.edit(f"{verb} {joint} of {sid}", [("fits", sid, new)])

    def _fit_clicked(self) -> None:
        """Fit afresh; a hand-corrected fit is replaced only if the user says so."""
        fit = self.session.project.fits.get(self.snapshot_id or "")
        if fit is not None and fit.manual and not self.ask_replace_manual(self.snapshot_id):
            self._say(f"Kept the hand-corrected fit of {self.snapshot_id}.")
            return
        self.refit(from_current=False)

    def ask_replace_manual(self, snapshot_id: str | None) -> bool:
        """Whether to replace a hand-corrected fit by a fresh one (tests answer this)."""
        return ask_replace_hand_fit(self, snapshot_id)

    def refit(self, *, from_current: bool) -> None:
        """Fit the shown snapshot in the background.

        ``from_current`` refits the unlocked joints from the current pose (locked joints
        keep their angle); otherwise the fit starts afresh from the rest pose.
        """
        sid = self.snapshot_id
        if sid is None:
            return
        project = detached(self.session.project)
        fit = project.fits.get(sid)
        if from_current and fit is None:
            return

        def work(progress: Progress) -> Fit:
            if from_current:
                return posing.refit(project, fit, progress=progress)
            return posing.compute_fit(project, sid, progress=progress)

        def done(new: Fit) -> None:
            verb = "Refit the unlocked joints of" if from_current else "Fit"
            self.session.edit(f"{verb} {sid}", [("fits", sid, new)])
            self._say(f"{sid}: IoU {new.iou:.3f}")

        self._say(f"Fitting {sid}…")
        self.runner.run(f"fit {sid}", work, done)

    def fit_all(self, *, manual_too: bool = False) -> None:
        """Fit every snapshot of the view without an up-to-date fit.

        Hand-corrected fits are kept (as ``herdstudio run`` keeps them) unless
        ``manual_too`` (the "Refit hand-corrected too" menu entry) asks to replace them.
        """
        plan = plan_fit_all(
            detached(self.session.project), self.snapshot_order(), manual_too=manual_too
        )
        if not plan.todo:
            self._say(f"Every snapshot already has an up-to-date fit.{plan.kept}")
            return

        def done(report: PipelineReport) -> None:
            fitted = [r.key for r in report.records if r.action == "computed"]
            if report.edit is not None:
                self.session.edit(f"Fit {len(fitted)} snapshots", report.edit.changes)
            self._say(plan.words(fitted))

        self._say(f"Fitting {len(plan.todo)} snapshots…")
        self.runner.run(FIT_ALL_JOB, plan.work, done)

    def link_views(self) -> None:
        """Link the two views' cycles in the background."""
        project = detached(self.session.project)

        def done(link) -> None:
            self.session.edit("Link the two views", [("link", "", link)])

        self.runner.run(LINK_JOB, lambda _p: link_step.compute_link(project), done)

    def pick_link_shift(self, shift: int, reversed_: bool) -> None:
        """Set the link to a shift and direction the user clicked in the link plot (undoable)."""
        link = self.session.project.link
        if link is not None:
            picked = pick_shift(link, shift, reversed_)
            self.session.edit("Pick the link's shift", [("link", "", picked)])

    # -- signals ------------------------------------------------------------------------

    def _on_preview(self, joint: str, pose: Pose) -> None:
        self._pending_joint, self._pending_pose = joint, pose
        self._iou_timer.start()

    def _update_preview_iou(self) -> None:
        fit = self.session.project.fits.get(self.snapshot_id or "")
        if fit is None or self._pending_pose is None or self._pending_joint is None:
            return
        joint, pose = self._pending_joint, self._pending_pose
        preview = hand_edits.set_joint_rotation(self.session.project, fit, joint, pose[joint])
        self.preview_iou = preview.iou
        self.iou_label.setText(f"IoU {self.preview_iou:.3f} (was {fit.iou:.3f})")

    def _on_drag_cancelled(self) -> None:
        """A drag back to where it started: no step; the IoU shows the fit's own again."""
        self._iou_timer.stop()
        self._pending_pose = None
        self._show_fit(self.session.project.fits.get(self.snapshot_id or ""))

    def _on_strip_current(self, item, _old) -> None:
        if item is not None:
            self.select_snapshot(item.data(Qt.ItemDataRole.UserRole))

    def _on_replaced(self) -> None:
        """Another project: the view box at once (the template editor reads it), the
        strip and the canvas once shown."""
        refill_view_box(self.view_box, self.session.project)
        self._deferred.request(full=True)

    def _on_photo(self) -> None:
        """A photo arrived: the strip's silhouettes and a crop shown without it catch up."""
        if self.thumbnails.pending or self._without_photo:
            self._deferred.request()

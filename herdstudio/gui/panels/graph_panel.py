"""The graph panel: see the snapshot graph, recompute the cycle, correct it by hand.

Nodes are laid out from the distance matrix (``core.layout.classical_mds``); the cycle
is the core's ``Cycle``. Recompute runs ``core.ordering`` in the JobRunner. Dragging
thumbnails in the cycle strip pins that order (``OrderingConstraints.pinned``), which the
optimizer then respects; dragging one out to "Left out" excludes it. Every change is one
undoable session edit. The reasons, staleness and layout (``graph_facts``) come from the
recompute job, or from a background job while the panel is hidden, so a redraw on the GUI
thread only looks them up; the graph's nodes are drawn a turn after its edges.
"""

from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import QPoint, Qt
from PySide6.QtGui import QPixmap
from PySide6.QtWidgets import (
    QComboBox,
    QFrame,
    QHBoxLayout,
    QLabel,
    QMenu,
    QProgressBar,
    QPushButton,
    QScrollArea,
    QSplitter,
    QVBoxLayout,
    QWidget,
)

from herdstudio.core.order.quality import stored_quality
from herdstudio.core.project.model import Cycle, OrderingConstraints, Project
from herdstudio.gui.panels.background import detached
from herdstudio.gui.panels.cycle_edits import CycleEditor, job_name
from herdstudio.gui.panels.cycle_strip import ThumbStrip, shelf_caption
from herdstudio.gui.panels.deferred import DeferredRefresh, EditRefresh
from herdstudio.gui.panels.graph_facts import FactsCache, GraphFacts, graph_facts
from herdstudio.gui.panels.graph_view import GraphScene, GraphView
from herdstudio.gui.panels.ordering_form import OrderingForm
from herdstudio.gui.panels.thumbnails import Thumbnails, feed
from herdstudio.gui.session import Session
from herdstudio.gui.view_box import refill_view_box
from herdstudio.gui.workers import Job, JobRunner

FACTS_JOB = "graph facts"
WATCHED = ("views", "snapshots", "constraints", "distances", "cycles", "parameters")


class GraphPanel(QWidget):
    """Snapshot graph, ordering parameters, the cost, and the editable cycle strip."""

    def __init__(self, session: Session, runner: JobRunner, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.session = session
        self.runner = runner
        self.facts = FactsCache()
        self.editor = CycleEditor(session, runner, self, facts=self.facts)
        self.thumbnails = Thumbnails(72)
        self._facts_jobs: list[Job] = []
        self.view_box = QComboBox()
        self.view_box.setToolTip("Which view's snapshots to order")
        self.graph = GraphView()
        self.form = OrderingForm(session)
        self.recompute_button = QPushButton("Recompute")
        self.recompute_button.setToolTip("Compute the distances (if needed) and the cycle (F5)")
        self.recompute_button.setShortcut("F5")
        self.unpin_button = QPushButton("Unpin order")
        self.unpin_button.setToolTip("Forget the hand-made order; let the optimizer choose")
        self.progress = QProgressBar()
        self.progress.setRange(0, 1000)
        self.progress.setTextVisible(False)
        self.progress.setMaximumHeight(6)
        self.progress.hide()
        self.status = QLabel()
        self.status.setWordWrap(True)
        self.cost_label = QLabel()
        self.cost_label.setTextFormat(Qt.TextFormat.RichText)
        self.strip = ThumbStrip(
            reorderable=True, icon=72, placeholder="Press Recompute to find the motion cycle"
        )
        self.strip.setToolTip("Drag to reorder (pins the order); drag out or Delete to leave out")
        self.shelf = ThumbStrip(
            reorderable=False, icon=56, placeholder="Nothing left out; drag a frame here to drop it"
        )
        self.shelf.setToolTip(
            "Left out, each with its reason (hover a frame): excluded, partial, seen from "
            "the front or behind, lying, a piece, a calf, outlier; drag into the cycle to pin"
        )
        self.quality_label = QLabel()
        self.quality_label.setWordWrap(True)
        self.quality_label.setTextFormat(Qt.TextFormat.RichText)
        self._deferred = DeferredRefresh(
            self, lambda full: self.refresh() if full else self._refresh_view()
        )
        self._build()
        self._connect()
        self.refresh()

    # -- construction ---------------------------------------------------------------

    def _build(self) -> None:
        side = QVBoxLayout()
        side.addWidget(_heading("View"))
        side.addWidget(self.view_box)
        side.addWidget(_heading("Parameters"))
        side.addWidget(self.form)
        buttons = QHBoxLayout()
        buttons.addWidget(self.recompute_button)
        buttons.addWidget(self.unpin_button)
        side.addLayout(buttons)
        side.addWidget(self.progress)
        side.addWidget(_heading("Cost"))
        side.addWidget(self.cost_label)
        side.addWidget(_heading("Quality"))
        side.addWidget(self.quality_label)
        side.addWidget(_legend())
        side.addWidget(self.status)
        side.addStretch(1)
        side_widget = QWidget()
        side_widget.setLayout(side)
        side_scroll = QScrollArea()
        side_scroll.setWidget(side_widget)
        side_scroll.setWidgetResizable(True)
        side_scroll.setFrameShape(QFrame.Shape.NoFrame)
        side_scroll.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        side_scroll.setMinimumWidth(250)
        side_scroll.setMaximumWidth(320)
        splitter = QSplitter()
        splitter.addWidget(self.graph)
        splitter.addWidget(side_scroll)
        splitter.setStretchFactor(0, 1)
        bottom = QHBoxLayout()
        cycle_box = QVBoxLayout()
        cycle_box.addWidget(_heading("Cycle (drag to reorder)"))
        cycle_box.addWidget(self.strip)
        shelf_box = QVBoxLayout()
        shelf_box.addWidget(_heading("Left out"))
        shelf_box.addWidget(self.shelf)
        bottom.addLayout(cycle_box, 3)
        bottom.addLayout(shelf_box, 1)
        layout = QVBoxLayout(self)
        layout.addWidget(splitter, 1)
        layout.addLayout(bottom)

    def _connect(self) -> None:
        EditRefresh(self.session, self._deferred, WATCHED)
        self.session.undo_stack.indexChanged.connect(self._prefetch)
        self.session.project_replaced.connect(self._on_replaced)
        feed().ready.connect(self._on_photo)
        self.view_box.currentIndexChanged.connect(lambda _i: self._refresh_view())
        self.recompute_button.clicked.connect(self.recompute)
        self.unpin_button.clicked.connect(self.unpin)
        self.strip.reordered.connect(lambda order: self._edit("reorder", order))
        self.strip.dragged_out.connect(lambda sid, _pos: self._edit("leave_out", sid))
        self.strip.delete_requested.connect(lambda sid: self._edit("leave_out", sid))
        self.editor.message.connect(self.status.setText)
        self.shelf.dragged_out.connect(self._on_shelf_dragged_out)
        self.graph.node_menu_requested.connect(self._node_menu)
        self.runner.progress.connect(self._on_progress)
        self.runner.finished.connect(self._on_finished)
        self.runner.failed.connect(self._on_failed)

    # -- reading the model ------------------------------------------------------------

    @property
    def view_id(self) -> str | None:
        """The view whose cycle is shown."""
        return self.view_box.currentData()

    def refresh(self) -> None:
        """Rebuild everything from the project (after open, or a view was added)."""
        refill_view_box(self.view_box, self.session.project)
        self.view_box.setEnabled(self.view_box.count() > 1)
        self._refresh_view()

    def _refresh_view(self) -> None:
        project, view = self.session.project, self.view_id
        cycle = project.cycles.get(view) if view else None
        distances = project.distances.get(view) if view else None
        facts = self.facts.get(project, view) if view else None
        self._show_graph(project, view, distances, cycle, facts)
        self._show_strips(project, view, cycle, facts)
        self._show_cost(project, view, cycle, facts)
        pinned = bool(view and project.constraints.get(view, OrderingConstraints()).pinned)
        self.unpin_button.setEnabled(pinned)
        self.recompute_button.setEnabled(view is not None)

    def _prefetch(self, *_: object) -> None:
        """Hidden after an edit: work the graph's facts out in the background, so that
        showing the tab only looks them up. A job of the runner's pool but not one of its
        named jobs: it outlives nothing (its result goes to this panel, if still there)."""
        project, view = self.session.project, self.view_id
        if self.isVisible() or view is None or self.facts.holds(project, view):
            return
        copy = detached(project)
        job = Job(FACTS_JOB, lambda _progress: (view, graph_facts(copy, view)))
        job.signals.done.connect(self._on_facts)
        self._facts_jobs = [j for j in self._facts_jobs if not j.ended.is_set()] + [job]
        self.runner.pool.start(job)

    def _on_facts(self, result: tuple[str, GraphFacts]) -> None:
        self.facts.put(*result)

    def _show_graph(self, project: Project, view, distances, cycle, facts) -> None:
        if view is None:
            self.graph.show_graph(None, "Open a photo and cut some animals out first")
            return
        if distances is None or len(distances.snapshot_ids) < 2:
            self.graph.show_graph(None, "Press Recompute to order the snapshots")
            return
        ids = tuple(s for s in distances.snapshot_ids if s in project.snapshots)
        keep = [distances.snapshot_ids.index(s) for s in ids]
        matrix = distances.matrix[np.ix_(keep, keep)]
        positions = facts.positions[keep]
        self.graph.show_graph(
            GraphScene(
                ids=ids,
                positions=positions,
                distances=matrix,
                thumbnails={s: self.thumbnails.get(project, s) for s in ids},
                order=cycle.order if cycle else (),
                closed=bool(cycle and cycle.kind == "full"),
                outliers=frozenset(cycle.outliers if cycle else ()),
                extremes=tuple(cycle.extremes if cycle else ()),
                excluded=frozenset(s for s in ids if project.snapshots[s].excluded),
                names={s: project.snapshots[s].name for s in ids},
            )
        )

    def _show_strips(self, project: Project, view, cycle, facts: GraphFacts | None) -> None:
        order = [s for s in (cycle.order if cycle else ()) if s in project.snapshots]
        reasons, flagged = (facts.reasons, facts.flagged) if facts else ({}, {})
        strip = []
        for k, sid in enumerate(order):
            entry = self._entry(project, sid, str(k + 1))
            strip.append(
                (*entry[:3], f"{entry[3]}: flagged, {flagged[sid]}" if sid in flagged else entry[3])
            )
        self.strip.set_items(strip)
        shelf = []
        for snapshot in project.snapshots_of(view) if view else []:
            if snapshot.id in order or snapshot.id not in reasons:
                continue
            why = reasons[snapshot.id]
            entry = self._entry(project, snapshot.id, shelf_caption(why))
            shelf.append((*entry[:3], f"{entry[3]}: {why}"))
        self.shelf.set_items(shelf)

    def _entry(
        self, project: Project, snapshot_id: str, caption: str
    ) -> tuple[str, str, QPixmap, str]:
        snapshot = project.snapshots[snapshot_id]
        label = snapshot.name or snapshot.id
        return snapshot_id, caption, self.thumbnails.get(project, snapshot_id), label

    def _show_cost(
        self, project: Project, view, cycle: Cycle | None, facts: GraphFacts | None
    ) -> None:
        self._show_quality(project, view, cycle)
        if cycle is None:
            self.cost_label.setText("<i>No cycle yet</i>")
            self.status.setText("")
            return
        kind = "full cycle (loops)" if cycle.kind == "full" else "half cycle (back and forth)"
        summary = f"<p>{len(cycle.order)} frames, {kind}</p>"
        if math.isnan(cycle.cost):
            scoring = self.runner.is_running(job_name(view))
            note = "Scoring the new order…" if scoring else "Not scored: press Recompute"
            self.cost_label.setText(f"<i>{note}</i>{summary}")
            return
        params = project.parameters
        cs, cu, cd = (cycle.terms.get(k, math.nan) for k in ("Cs", "Cu", "Cd"))
        rows = [
            ("C", cycle.cost, "total"),
            ("Cs", cs, "mean step"),
            ("λ1·Cu", params.lambda1 * cu, f"Cu = {cu:.4f}, unevenness"),
            ("λ2·(1−Cd)", params.lambda2 * (1 - cd), f"Cd = {cd:.4f}, coverage"),
        ]
        cells = "".join(
            f"<tr><td><b>{name}</b></td><td align='right'>{value:.4f}</td>"
            f"<td style='color:gray'>&nbsp;{note}</td></tr>"
            for name, value, note in rows
        )
        self.cost_label.setText(f"<table>{cells}</table>{summary}")
        stale = bool(facts and facts.stale)
        self.status.setText(
            "<span style='color:#b06000'>Out of date: the snapshots or parameters changed."
            " Press Recompute.</span>"
            if stale
            else ""
        )

    def _show_quality(self, project: Project, view, cycle: Cycle | None) -> None:
        """The cycle's verdict in words and the numbers behind it (``quality``)."""
        quality = None
        if cycle is not None and not math.isnan(cycle.cost):
            quality = stored_quality(cycle, project.distances.get(view))
        if quality is None:
            self.quality_label.setText("<i>No verdict yet</i>")
            return
        self.quality_label.setText(
            f"<b>{quality.verdict.capitalize()}</b>: {quality.frames} frames, mean step "
            f"{quality.mean_step:.2f} and worst {quality.worst_step:.2f} of the herd's median "
            "shape distance"
        )
        self.quality_label.setToolTip(quality.text)

    # -- edits -------------------------------------------------------------------------

    def select_snapshot(self, snapshot_id: str) -> None:
        """Show the snapshot's view and select its thumbnail."""
        snapshot = self.session.project.snapshots.get(snapshot_id)
        if snapshot is None:
            return
        if snapshot.view != self.view_id:
            self.view_box.setCurrentIndex(self.view_box.findData(snapshot.view))
        for strip in (self.strip, self.shelf):
            if snapshot_id in strip.ids():
                strip.setCurrentRow(strip.ids().index(snapshot_id))

    def recompute(self) -> None:
        """Order the current view in the background (F5)."""
        if self.view_id is None:
            return
        self.progress.setValue(0)
        self.progress.show()
        self.status.setText("Computing…")
        self.editor.recompute(self.view_id)

    def unpin(self) -> None:
        """Forget the hand-made order of the current view."""
        if self.view_id is not None:
            self.editor.unpin(self.view_id)

    # -- signals ---------------------------------------------------------------------

    def _on_replaced(self) -> None:
        """Another project: the view box at once, the graph and strips once shown."""
        refill_view_box(self.view_box, self.session.project)
        self.view_box.setEnabled(self.view_box.count() > 1)
        self._deferred.request(full=True)

    def _on_photo(self) -> None:
        """A thumbnail photo arrived: redraw with it if silhouettes are shown."""
        if self.thumbnails.pending:
            self._deferred.request()

    def _edit(self, verb: str, *args: object) -> None:
        """A hand edit of the current view's cycle (see ``cycle_edits.CycleEditor``)."""
        if self.view_id is not None:
            getattr(self.editor, verb)(self.view_id, *args)

    def _on_shelf_dragged_out(self, snapshot_id: str, global_pos: QPoint) -> None:
        gap = self.strip.global_gap(global_pos)
        if gap is not None:
            self._edit("bring_in", snapshot_id, gap)

    def _node_menu(self, snapshot_id: str, global_pos: QPoint) -> None:
        cycle = self.session.project.cycles.get(self.view_id)
        menu = QMenu(self)
        if cycle is not None and snapshot_id in cycle.order:
            menu.addAction("Leave out of the cycle", lambda: self._edit("leave_out", snapshot_id))
        elif cycle is not None:
            menu.addAction(
                "Add to the end of the cycle",
                lambda: self._edit("bring_in", snapshot_id, len(cycle.order)),
            )
        menu.exec(global_pos)

    def _on_progress(self, name: str, done: int, total: int) -> None:
        if self.view_id and name == job_name(self.view_id):
            self.progress.setRange(0, max(total, 1))
            self.progress.setValue(done)

    def _on_finished(self, name: str) -> None:
        if self.view_id and name == job_name(self.view_id):
            self.progress.hide()
            if self.status.text() == "Computing…":
                self.status.setText("")

    def _on_failed(self, name: str, message: str) -> None:
        if self.view_id and name == job_name(self.view_id):
            self.progress.hide()
            self._refresh_view()  # the previous cycle stays; its cost no longer "scoring"
            first = message.splitlines()[0] if message else "failed"
            self.status.setText(f"<span style='color:#c03030'>{first}</span>")


def _heading(text: str) -> QLabel:
    label = QLabel(text.upper())
    font = label.font()
    font.setPointSizeF(font.pointSizeF() * 0.85)
    font.setBold(True)
    label.setFont(font)
    label.setStyleSheet("color: palette(mid); padding-top: 6px;")
    return label


def _legend() -> QLabel:
    from herdstudio.gui.panels.graph_view import CYCLE_COLOR, EXTREME_COLOR, OUTLIER_COLOR

    def dot(color, text: str, shape: str = "●") -> str:
        return f"<span style='color:{color.name()}'>{shape}</span>&nbsp;{text}"

    label = QLabel(
        "&nbsp;&nbsp;".join(
            (
                dot(CYCLE_COLOR, "cycle"),
                dot(EXTREME_COLOR, "extreme", "■"),
                dot(OUTLIER_COLOR, "outlier"),
            )
        )
    )
    label.setTextFormat(Qt.TextFormat.RichText)
    label.setFrameShape(QFrame.Shape.NoFrame)
    return label

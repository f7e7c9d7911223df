"""The cut panel: cut animals out of a view's photo with GrabCut, strokes, brush and polygon.

Drag a rectangle (R) around an animal; the proposal appears as a blue overlay. Refine
with keys 0-3 (sure background, sure foreground, probable background, probable
foreground, as in OpenCV's grabcut sample), paint with the brush (B) or eraser (E), add
or cut away a polygon/lasso (P), re-run GrabCut (N) and accept (Enter) to make a snapshot.
Cuts are herd-aware (toggle "Herd"): accepted animals are background and prior for the
next. "Find similar" (S) proposes dashed boxes for the rest of the herd: click one (or Tab
to it and press Enter) to cut it, Delete dismisses it. Every cut-out has its own colour
and its name at its box; while a cut is in progress the others are dimmed.
The panel is widgets and wiring only: ``CutController`` holds what each gesture does.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtGui import QImage
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QHBoxLayout,
    QLabel,
    QSplitter,
    QVBoxLayout,
    QWidget,
)
from shiboken6 import isValid

from herdstudio.core.cut import segmentation as seg
from herdstudio.core.project.disk.imageio import load_image
from herdstudio.gui.canvas import ImageCanvas
from herdstudio.gui.cut import actions
from herdstudio.gui.cut.controller import CutController
from herdstudio.gui.cut.engine_setting import EngineSetting
from herdstudio.gui.cut.masks import MaskControls
from herdstudio.gui.cut.overlays import CutOverlays
from herdstudio.gui.cut.proposals import ProposalList, ProposalPicker
from herdstudio.gui.cut.tools import STROKE_KINDS, StrokeTool
from herdstudio.gui.imaging import display_image
from herdstudio.gui.panels.thumbnails import expect_photo, remember_photo
from herdstudio.gui.session import Session
from herdstudio.gui.snapshot_list import SnapshotList
from herdstudio.gui.workers import JobRunner

NOT_ON_DISK = "added; the project is not on disk yet (Ctrl+S saves it to a folder)."


class CutPanel(QWidget):
    """Cut animals out of a view's photo; accepted cuts become snapshots.

    Signals: ``image_loaded(view_id)`` once the view's photo is on the canvas.
    """

    image_loaded = Signal(str)

    def __init__(self, session: Session, runner: JobRunner, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.session = session
        self.runner = runner
        self.view_id: str | None = None
        self.image: np.ndarray | None = None
        self.selected_id = ""
        self.selected_ids: set[str] = set()
        self.canvas = ImageCanvas()
        self.controller = CutController(session, runner, lambda: self.image, self)
        self.overlays = CutOverlays(self.canvas)
        self.snapshots = SnapshotList(session, flag_memo=self.controller.flag_memo)
        self.status = QLabel(actions.HINT)
        self.status.setObjectName("hint")
        self.status.setWordWrap(True)
        self.position = QLabel()
        self.position.setObjectName("hint")
        self.canvas.hovered.connect(self._on_hover)
        self.canvas.zoom_changed.connect(lambda _zoom: self._on_hover(-1, -1))
        self.view_box = QComboBox()
        self.view_box.setToolTip("The view (photo) to cut from")
        self.view_box.currentIndexChanged.connect(self._on_view_chosen)
        self.size_box = QDoubleSpinBox()
        self.size_box.setRange(1, 500)
        self.size_box.setDecimals(0)
        self.size_box.setSuffix(" px")
        self.size_box.setToolTip("Brush radius in photo pixels ([ and ])")
        self.size_box.setValue(8)
        self.size_box.valueChanged.connect(self._on_size)
        self.mask_controls = MaskControls(self.overlays, lambda: set(self.selected_ids))
        self.mask_controls.changed.connect(self._render)
        self.addAction(self.mask_controls.hide_action)
        self.picker = ProposalPicker(self)
        self.proposal_list = ProposalList(self)
        self.engine_setting = EngineSetting(self.controller, self)
        self.engine_setting.message.connect(self._say)
        self._make_tools()
        self._build_layout()
        self.controller.drafts.changed.connect(self._render)
        self.controller.message.connect(self._say)
        self.snapshots.message.connect(self.status.setText)
        self.snapshots.selected.connect(self._on_selected)
        self.snapshots.selection.connect(self._on_selection)
        self.snapshots.filled.connect(self._render)  # the flags, filled in from the list
        session.undo_stack.indexChanged.connect(self._on_undo_index)
        self._undo_index = session.undo_stack.index()
        self._undo_count = session.undo_stack.count()
        self.snapshots.edit_requested.connect(self.controller.edit_again)
        session.changed.connect(self._on_changed)
        session.project_replaced.connect(self._on_project)
        runner.started.connect(self._update_actions)
        runner.finished.connect(self._update_actions)
        self._on_project()

    # -- construction ----------------------------------------------------------------

    def _make_tools(self) -> None:
        self.tools = actions.make_tools(self)
        self.tool_actions = actions.make_tool_actions(self)
        self.actions_by_name = actions.make_commands(self)
        self.set_tool("rect")

    def _build_layout(self) -> None:
        self.tool_panel = bar = actions.build_toolbar(self)
        self.actions_by_name["accept"].setObjectName("acceptAction")
        splitter = QSplitter(Qt.Orientation.Horizontal)
        splitter.addWidget(self.canvas)
        side = QSplitter(Qt.Orientation.Vertical)
        side.addWidget(self.snapshots)
        side.addWidget(self.proposal_list)
        splitter.addWidget(side)
        splitter.setStretchFactor(0, 1)
        splitter.setSizes([900, 220])
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(0)
        layout.addWidget(bar)
        layout.addWidget(splitter, 1)
        footer = QHBoxLayout()
        footer.setContentsMargins(8, 3, 8, 3)
        footer.addWidget(self.status, 1)
        footer.addWidget(self.position)
        layout.addLayout(footer)

    # -- tools -------------------------------------------------------------------------

    def set_tool(self, name: str) -> None:
        """Make ``name`` (a key of ``actions.TOOLS``) the active canvas tool."""
        self.canvas.tool = self.tools[name]  # type: ignore[assignment]
        self.tool_actions[name].setChecked(True)
        self.canvas.refresh_size_cursor()

    @property
    def tool_name(self) -> str:
        return next(name for name, tool in self.tools.items() if tool is self.canvas.tool)

    def _on_size(self, value: float) -> None:
        for tool in self.tools.values():
            if isinstance(tool, StrokeTool):
                tool.radius = float(value)
        self.canvas.refresh_size_cursor()

    def scale_size(self, factor: float) -> None:
        """Grow or shrink the brush by ``factor`` ([ and ])."""
        self.size_box.setValue(max(1.0, round(self.size_box.value() * factor)))

    def escape(self) -> None:
        """Esc: drop the polygon being drawn, else the cut in progress."""
        polygon = self.tools["polygon"]
        if polygon.points:  # type: ignore[attr-defined]
            polygon.cancel()  # type: ignore[attr-defined]
        else:
            self.controller.discard()

    # -- gestures ------------------------------------------------------------------------

    def on_rect(self, rect: tuple[int, int, int, int]) -> None:
        """A rectangle drawn: cut in it."""
        if self.view_id is not None:
            self.controller.start_rect(self.view_id, rect)

    def on_stroke(self, kind_name: str, points: np.ndarray) -> None:
        """A stroke drawn: a GrabCut hint, or a brush/eraser edit of the mask."""
        kind = STROKE_KINDS[kind_name]
        stroke = seg.Stroke(points, float(self.size_box.value()), kind.label)
        if kind.refines:
            self.controller.add_label_stroke(stroke)
        elif self.view_id is not None:
            self.controller.paint(self.view_id, stroke, f"{kind.title} stroke")

    def on_lasso(self, points: np.ndarray, subtract: bool) -> None:
        """Lasso clicks made: snap them to the photo's edges, then a polygon."""
        if self.view_id is not None:
            self.controller.lasso(self.view_id, points, subtract)

    def on_polygon(self, points: np.ndarray, subtract: bool) -> None:
        """A polygon closed: add it to the mask, or cut it away."""
        if self.view_id is not None:
            self.controller.polygon(self.view_id, points, subtract)

    def select_snapshot(self, snapshot_id: str) -> None:
        """Select a snapshot in the list (it is outlined on the photo)."""
        snapshot = self.session.project.snapshots.get(snapshot_id)
        if snapshot is not None and snapshot.view != self.view_id:
            self.show_view(snapshot.view)
        self.snapshots.select(snapshot_id)

    def accept(self) -> str | None:
        """Accept the draft as a snapshot, select it alone and go back to the Rectangle
        tool (the next animal starts with a box, or a click on a proposal); with no cut
        in progress, Enter cuts the focused proposal instead."""
        draft = self.controller.draft
        if (draft is None or not draft.has_mask) and self.controller.proposals:
            self.cut_proposal(self.picker.focused)
            return None
        snapshot_id = self.controller.accept()
        if snapshot_id:
            self.snapshots.select(snapshot_id)
            self.set_tool("rect")
        return snapshot_id

    # -- proposals -----------------------------------------------------------------------

    def find_similar(self) -> None:
        """Propose boxes for the rest of the herd (dashed boxes on the photo)."""
        if self.view_id is not None:
            self.controller.find_similar(self.view_id)

    @property
    def focused_proposal(self) -> int:
        return self.picker.focused

    def cut_proposal(self, index: int) -> None:
        """Cut the animal in proposal ``index``."""
        if self.view_id is not None and 0 <= index < len(self.controller.proposals):
            self.controller.cut_proposal(self.view_id, index)

    def dismiss_proposal(self) -> None:
        """Dismiss the focused proposal."""
        if 0 <= self.picker.focused < len(self.controller.proposals):
            self.controller.dismiss_proposal(self.picker.focused)

    def _say(self, text: str) -> None:
        """The controller's status line; on a project not on disk yet, an accepted cut is
        not "saved in the project": say where it is."""
        if self.session.project.folder is None:
            text = text.replace(" saved in the project.", " " + NOT_ON_DISK)
        self.status.setText(text)

    def on_herd_toggled(self, checked: bool) -> None:
        """Herd-aware cutting on or off (said in the status line)."""
        self.controller.herd_aware = bool(checked)
        self.status.setText(
            "Herd-aware cutting on: accepted animals are background for new cuts."
            if checked
            else "Herd-aware cutting off: each animal is cut on its own."
        )

    def _on_undo_index(self, index: int) -> None:
        """Undo and redo say what they did in the status line (a new step says it itself)."""
        stack = self.session.undo_stack
        if not isValid(stack) or not isValid(self.status):  # the window is closing
            return
        count, previous = stack.count(), self._undo_index
        if index < previous:
            self.status.setText(f"Undone: {stack.text(index)}.")
        elif index > previous and count == self._undo_count:
            self.status.setText(f"Redone: {stack.text(index - 1)}.")
        self._undo_index, self._undo_count = index, count

    # -- views and rendering -----------------------------------------------------------

    def _on_project(self) -> None:
        self.controller.drafts.draft = None
        self.view_box.blockSignals(True)
        self.view_box.clear()
        for view in self.session.project.views.values():
            self.view_box.addItem(f"{view.id} · {Path(view.image).name}", view.id)
        self.view_box.blockSignals(False)
        views = list(self.session.project.views)
        self.show_view(views[0] if views else None)

    def _on_view_chosen(self, index: int) -> None:
        view_id = self.view_box.itemData(index)
        if view_id and view_id != self.view_id:
            self.show_view(view_id)

    def show_view(self, view_id: str | None) -> None:
        """Load and show a view's photo (in the background) and its snapshots."""
        self.view_id = view_id
        self.controller.clear_proposals()
        self.image = None
        self.canvas.set_image(None)
        self.snapshots.set_view(view_id)
        index = self.view_box.findData(view_id)
        if index >= 0 and index != self.view_box.currentIndex():
            self.view_box.blockSignals(True)
            self.view_box.setCurrentIndex(index)
            self.view_box.blockSignals(False)
        self._render()
        if view_id is None:
            return
        path = self.session.project.image_path(view_id)
        expect_photo(self.session.project, view_id)  # other panels wait for it, not read it
        self.runner.run(
            "load photo",
            lambda progress: _loaded(load_image(path)),
            lambda loaded: self._on_image(view_id, *loaded),
        )

    def _on_image(self, view_id: str, image: np.ndarray, shown: QImage | None = None) -> None:
        if view_id != self.view_id:
            return
        self.image = image
        remember_photo(self.session.project, view_id, image)
        self.canvas.set_image(image, shown)
        self.canvas.fit_to_window()
        self.size_box.setValue(max(3.0, round(min(image.shape[:2]) / 80)))
        self._render()
        self.image_loaded.emit(view_id)

    def _on_changed(self, field: str, key: str) -> None:
        if field == "views":
            self._on_project_views()
        elif field == "snapshots":
            self._render()

    def _on_project_views(self) -> None:
        current = self.view_id
        self._on_project()
        if current in self.session.project.views:
            self.show_view(current)

    def _on_hover(self, x: float, y: float) -> None:
        width, height = self.canvas.image_size()
        where = f"x {int(x)}, y {int(y)}   " if 0 <= x < width and 0 <= y < height else ""
        self.position.setText(f"{where}{width}×{height} px   {self.canvas.zoom():.0%}")

    def _on_selected(self, snapshot_id: str) -> None:
        self.selected_id = snapshot_id

    def _on_selection(self, ids: list[str]) -> None:
        self.selected_ids = set(ids)
        self._render()

    def _render(self) -> None:
        draft = self.controller.draft
        if draft is not None and draft.view != self.view_id:
            draft = None
        self.overlays.show_draft(draft)
        self.overlays.photo_side = max(self.canvas.image_size())
        hidden = draft.snapshot_id if draft is not None else None
        self.overlays.show_snapshots(
            self.session.project,
            self.view_id,
            self.selected_ids,
            hidden,
            cutting=draft is not None,
            flags=self.snapshots.flags,
        )
        if not self.overlays.drawn_all:  # a big herd's tints, a few per event-loop turn
            QTimer.singleShot(0, self, self._render)
        self._update_actions()

    def _update_actions(self, *_: object) -> None:
        draft = self.controller.draft
        self.actions_by_name["cancel"].setEnabled(self.runner.is_running("grabcut"))
        self.actions_by_name["accept"].setEnabled(draft is not None and draft.has_mask)


def _loaded(image: np.ndarray) -> tuple[np.ndarray, QImage]:
    """The photo and the image the canvas draws, made in the worker (not the GUI thread)."""
    return image, display_image(image)

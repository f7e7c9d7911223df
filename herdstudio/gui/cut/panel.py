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

from collections.abc import Callable
from pathlib import Path

import numpy as np
from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtGui import QAction, QActionGroup, QImage, QKeySequence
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
from herdstudio.gui.cut.controller import CutController
from herdstudio.gui.cut.masks import MaskControls
from herdstudio.gui.cut.overlays import CutOverlays
from herdstudio.gui.cut.proposals import ProposalList, ProposalPicker
from herdstudio.gui.cut.tools import STROKE_KINDS, LassoTool, PolygonTool, RectTool, StrokeTool
from herdstudio.gui.imaging import display_image
from herdstudio.gui.panels.thumbnails import expect_photo, remember_photo
from herdstudio.gui.session import Session
from herdstudio.gui.snapshot_list import SnapshotList
from herdstudio.gui.tool_panel import ToolPanel
from herdstudio.gui.workers import JobRunner

TOOLS = (
    ("rect", "Rectangle", "R", "Drag a rectangle around an animal: GrabCut proposes a cut"),
    ("bg", "0 Sure BG", "0", "Stroke: sure background (key 0)"),
    ("fg", "1 Sure FG", "1", "Stroke: sure foreground (key 1)"),
    ("probable_bg", "2 Prob. BG", "2", "Stroke: probable background (key 2)"),
    ("probable_fg", "3 Prob. FG", "3", "Stroke: probable foreground (key 3)"),
    ("brush", "Brush", "B", "Paint the mask directly"),
    ("eraser", "Eraser", "E", "Erase from the mask directly"),
    ("polygon", "Polygon", "P", "Click vertices or drag a lasso; Ctrl or right button cuts away"),
    ("lasso", "Lasso", "L", "Click along the outline: the path snaps to the photo's edges"),
)
HINT = (
    "R rectangle · 0-3 GrabCut strokes · B brush · E eraser · P polygon · L lasso · [ ] size · "
    "N re-run · Enter accept · Esc discard · S find similar · wheel zoom · "
    "Space/middle drag pan · F fit"
)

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
        self.status = QLabel(HINT)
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
        self.tools: dict[str, object] = {
            "rect": RectTool(self.canvas),
            "polygon": PolygonTool(self.canvas),
            "lasso": LassoTool(self.canvas),
        }
        for name, kind in STROKE_KINDS.items():
            tool = StrokeTool(self.canvas, kind, self.size_box.value())
            tool.finished.connect(lambda points, k=kind: self._on_stroke(k.name, points))
            self.tools[name] = tool
        self.tools["rect"].finished.connect(self._on_rect)  # type: ignore[attr-defined]
        self.tools["polygon"].finished.connect(self._on_polygon)  # type: ignore[attr-defined]
        self.tools["lasso"].finished.connect(self._on_lasso)  # type: ignore[attr-defined]
        self.tool_actions: dict[str, QAction] = {}
        group = QActionGroup(self)
        for name, text, key, tip in TOOLS:
            action = self._action(text, key, tip, lambda _=False, n=name: self.set_tool(n))
            action.setCheckable(True)
            group.addAction(action)
            self.tool_actions[name] = action
        self.actions_by_name = {
            "rerun": self._action("Re-run", "N", "Run GrabCut again (N)", self.controller.rerun),
            "accept": self._action(
                "Accept", "Return", "Make the cut a snapshot (Enter)", self.accept
            ),
            "discard": self._action(
                "Discard", "Escape", "Drop the cut in progress (Esc)", self._escape
            ),
            "cancel": self._action("Stop", "", "Stop the running GrabCut", self.controller.cancel),
            "fit": self._action(
                "Fit", "F", "Fit the photo to the window (F)", self.canvas.fit_to_window
            ),
            "smaller": self._action(
                "Smaller", "[", "Smaller brush ([)", lambda: self._scale_size(1 / 1.25)
            ),
            "larger": self._action(
                "Larger", "]", "Larger brush (])", lambda: self._scale_size(1.25)
            ),
            "undo_point": self._action(
                "", "Backspace", "Remove the last polygon vertex", self.tools["polygon"].undo_point
            ),  # type: ignore[attr-defined]
            "similar": self._action(
                "Find similar",
                "S",
                "Propose boxes for the animals not cut yet (S)",
                self.find_similar,
            ),
            "snap": self._action(
                "Snap",
                "",
                "Brush and eraser strokes claim the photo regions they cover (a stroke along "
                "a leg claims the leg)",
                lambda checked=False: setattr(self.controller, "snap", bool(checked)),
            ),
            "cut_all": self._action(
                "Cut all boxes",
                "",
                "Cut every proposed box and the rectangle together: each pixel goes to one "
                "animal; earlier cuts not corrected by hand may give pixels back",
                lambda: self.view_id is not None and self.controller.cut_all_boxes(self.view_id),
            ),
            "herd": self._action(
                "Herd",
                "",
                "Herd-aware cutting: accepted animals are sure background and their colours "
                "and shapes guide the next cut (strokes always win)",
                self._on_herd_toggled,
            ),
            "dismiss": self._action(
                "", "Delete", "Dismiss the focused proposal (Delete)", self.dismiss_proposal
            ),
        }
        self.actions_by_name["snap"].setCheckable(True)
        self.actions_by_name["herd"].setCheckable(True)
        self.actions_by_name["herd"].setChecked(True)
        self.actions_by_name["dismiss"].setShortcutContext(Qt.ShortcutContext.WidgetShortcut)
        self.canvas.addAction(self.actions_by_name["dismiss"])
        self.actions_by_name["accept"].setShortcuts([QKeySequence("Return"), QKeySequence("Enter")])
        self.actions_by_name["accept"].setShortcutContext(Qt.ShortcutContext.WidgetShortcut)
        self.canvas.addAction(self.actions_by_name["accept"])
        self.set_tool("rect")

    def _action(self, text: str, key: str, tip: str, slot: Callable[..., object]) -> QAction:
        action = QAction(text, self)
        if key:
            action.setShortcut(QKeySequence(key))
            tip = tip if f"({key}" in tip else f"{tip} ({key})"
        action.setToolTip(tip)
        action.setShortcutContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
        action.triggered.connect(slot)
        self.addAction(action)
        return action

    def _build_layout(self) -> None:
        bar = ToolPanel("cutTools")  # wraps onto a second row: no tool is ever hidden
        bar.addWidget(QLabel(" View "))
        bar.addWidget(self.view_box)
        bar.addSeparator()
        for name, *_ in TOOLS:
            bar.addAction(self.tool_actions[name])
            if name in ("rect", "probable_fg", "eraser"):
                bar.addSeparator()
        bar.addWidget(QLabel(" Size "))
        bar.addWidget(self.size_box)
        bar.addSeparator()
        for name in ("snap", "similar", "cut_all", "herd"):
            bar.addAction(self.actions_by_name[name])
        bar.addSeparator()
        bar.addWidget(self.mask_controls)
        bar.addSeparator()
        for name in ("rerun", "cancel", "accept", "discard", "fit"):
            bar.addAction(self.actions_by_name[name])
        self.actions_by_name["accept"].setObjectName("acceptAction")
        self.tool_panel = bar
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
        """Make ``name`` (a key of ``TOOLS``) the active canvas tool."""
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

    def _scale_size(self, factor: float) -> None:
        self.size_box.setValue(max(1.0, round(self.size_box.value() * factor)))

    def _escape(self) -> None:
        polygon = self.tools["polygon"]
        if polygon.points:  # type: ignore[attr-defined]
            polygon.cancel()  # type: ignore[attr-defined]
        else:
            self.controller.discard()

    # -- gestures ------------------------------------------------------------------------

    def _on_rect(self, rect: tuple[int, int, int, int]) -> None:
        if self.view_id is not None:
            self.controller.start_rect(self.view_id, rect)

    def _on_stroke(self, kind_name: str, points: np.ndarray) -> None:
        kind = STROKE_KINDS[kind_name]
        stroke = seg.Stroke(points, float(self.size_box.value()), kind.label)
        if kind.refines:
            self.controller.add_label_stroke(stroke)
        elif self.view_id is not None:
            self.controller.paint(self.view_id, stroke, f"{kind.title} stroke")

    def _on_lasso(self, points: np.ndarray, subtract: bool) -> None:
        if self.view_id is not None:
            self.controller.lasso(self.view_id, points, subtract)

    def _on_polygon(self, points: np.ndarray, subtract: bool) -> None:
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

    def _on_herd_toggled(self, checked: bool) -> None:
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

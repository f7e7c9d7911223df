"""The cut panel's tools and commands: the tool table, their shortcuts and the tool bar.

The panel keeps what the commands do; this module only names them, gives them keys and
tips, and lays them out (a ``ToolPanel`` that wraps onto a second row, so none is hidden).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QActionGroup, QKeySequence
from PySide6.QtWidgets import QLabel, QWidget

from herdstudio.gui.cut.tools import STROKE_KINDS, LassoTool, PolygonTool, RectTool, StrokeTool
from herdstudio.gui.tool_panel import ToolPanel

if TYPE_CHECKING:
    from herdstudio.gui.cut.panel import CutPanel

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


def add_action(widget: QWidget, text: str, key: str, tip: str, slot: Callable) -> QAction:
    """An action of ``widget`` (its shortcut works in the widget and its children)."""
    action = QAction(text, widget)
    if key:
        action.setShortcut(QKeySequence(key))
        tip = tip if f"({key}" in tip else f"{tip} ({key})"
    action.setToolTip(tip)
    action.setShortcutContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
    action.triggered.connect(slot)
    widget.addAction(action)
    return action


def make_tools(panel: CutPanel) -> dict[str, object]:
    """The canvas tools by ``TOOLS`` name, their gestures wired to the panel."""
    tools: dict[str, object] = {
        "rect": RectTool(panel.canvas),
        "polygon": PolygonTool(panel.canvas),
        "lasso": LassoTool(panel.canvas),
    }
    for name, kind in STROKE_KINDS.items():
        tool = StrokeTool(panel.canvas, kind, panel.size_box.value())
        tool.finished.connect(lambda points, k=kind: panel.on_stroke(k.name, points))
        tools[name] = tool
    tools["rect"].finished.connect(panel.on_rect)  # type: ignore[attr-defined]
    tools["polygon"].finished.connect(panel.on_polygon)  # type: ignore[attr-defined]
    tools["lasso"].finished.connect(panel.on_lasso)  # type: ignore[attr-defined]
    return tools


def make_tool_actions(panel: CutPanel) -> dict[str, QAction]:
    """One checkable action a tool, in one exclusive group."""
    actions: dict[str, QAction] = {}
    group = QActionGroup(panel)
    for name, text, key, tip in TOOLS:
        action = add_action(panel, text, key, tip, lambda _=False, n=name: panel.set_tool(n))
        action.setCheckable(True)
        group.addAction(action)
        actions[name] = action
    return actions


def make_commands(panel: CutPanel) -> dict[str, QAction]:
    """The panel's commands by name (re-run, accept, discard, find similar, ...)."""
    control, act = panel.controller, lambda *args: add_action(panel, *args)
    commands = {
        "rerun": act("Re-run", "N", "Run GrabCut again (N)", control.rerun),
        "accept": act("Accept", "Return", "Make the cut a snapshot (Enter)", panel.accept),
        "discard": act("Discard", "Escape", "Drop the cut in progress (Esc)", panel.escape),
        "cancel": act("Stop", "", "Stop the running GrabCut", control.cancel),
        "fit": act("Fit", "F", "Fit the photo to the window (F)", panel.canvas.fit_to_window),
        "smaller": act("Smaller", "[", "Smaller brush ([)", lambda: panel.scale_size(1 / 1.25)),
        "larger": act("Larger", "]", "Larger brush (])", lambda: panel.scale_size(1.25)),
        "undo_point": act(
            "", "Backspace", "Remove the last polygon vertex", panel.tools["polygon"].undo_point
        ),  # type: ignore[attr-defined]
        "similar": act(
            "Find similar", "S", "Propose boxes for the animals not cut yet (S)", panel.find_similar
        ),
        "snap": act(
            "Snap",
            "",
            "Brush and eraser strokes claim the photo regions they cover (a stroke along "
            "a leg claims the leg)",
            lambda checked=False: setattr(control, "snap", bool(checked)),
        ),
        "cut_all": act(
            "Cut all boxes",
            "",
            "Cut every proposed box and the rectangle together: each pixel goes to one "
            "animal; earlier cuts not corrected by hand may give pixels back",
            lambda: panel.view_id is not None and control.cut_all_boxes(panel.view_id),
        ),
        "herd": act(
            "Herd",
            "",
            "Herd-aware cutting: accepted animals are sure background and their colours "
            "and shapes guide the next cut (strokes always win)",
            panel.on_herd_toggled,
        ),
        "dismiss": act(
            "", "Delete", "Dismiss the focused proposal (Delete)", panel.dismiss_proposal
        ),
    }
    commands["snap"].setCheckable(True)
    commands["herd"].setCheckable(True)
    commands["herd"].setChecked(True)
    accept = commands["accept"]
    accept.setShortcuts([QKeySequence("Return"), QKeySequence("Enter")])
    accept.setObjectName("acceptAction")
    for name in ("dismiss", "accept"):  # only while the canvas has the focus
        commands[name].setShortcutContext(Qt.ShortcutContext.WidgetShortcut)
        panel.canvas.addAction(commands[name])
    return commands


def build_toolbar(panel: CutPanel) -> ToolPanel:
    """The tool bar: view, tools, brush size, herd commands and engine, masks, cut commands."""
    bar = ToolPanel("cutTools")
    bar.addWidget(QLabel(" View "))
    bar.addWidget(panel.view_box)
    bar.addSeparator()
    for name, *_ in TOOLS:
        bar.addAction(panel.tool_actions[name])
        if name in ("rect", "probable_fg", "eraser"):
            bar.addSeparator()
    bar.addWidget(QLabel(" Size "))
    bar.addWidget(panel.size_box)
    bar.addSeparator()
    for name in ("snap", "similar", "cut_all", "herd"):
        bar.addAction(panel.actions_by_name[name])
    bar.addWidget(panel.engine_setting)
    bar.addSeparator()
    bar.addWidget(panel.mask_controls)
    bar.addSeparator()
    for name in ("rerun", "cancel", "accept", "discard", "fit"):
        bar.addAction(panel.actions_by_name[name])
    return bar

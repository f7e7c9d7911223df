"""Issue 13 (5): the template editor of a 3-D skeleton, driven with the mouse and keyboard."""

import numpy as np
import pytest
from factories.shell_helpers import shown
from PySide6.QtCore import QPoint, Qt
from PySide6.QtTest import QTest

from herdstudio.core.pose.kinematics import forward_kinematics
from herdstudio.core.pose.template_json import load_template
from herdstudio.core.project.model import Project
from herdstudio.gui.panels.template_editor import TemplateEditor
from herdstudio.gui.session import Session

NONE = Qt.KeyboardModifier.NoModifier


def _drag(widget, start: QPoint, end: QPoint, modifier=NONE, steps: int = 6) -> None:
    QTest.mousePress(widget, Qt.MouseButton.LeftButton, modifier, start)
    for k in range(1, steps + 1):
        QTest.mouseMove(widget, start + (end - start) * (k / steps))
    QTest.mouseRelease(widget, Qt.MouseButton.LeftButton, modifier, end)


def _click(widget, at: QPoint) -> None:
    QTest.mouseClick(widget, Qt.MouseButton.LeftButton, NONE, at)


@pytest.fixture
def editor(qtbot, tmp_path):
    project = Project()
    project.folder = tmp_path / "herd.herd"
    project.folder.mkdir()
    editor = shown(qtbot, TemplateEditor(Session(project)), (1500, 800))
    editor.load("quadruped")
    return editor


def _joint(editor, name):
    return editor.template.joints[editor.template.index(name)]


def _world(template, name):
    return forward_kinematics(template)[template.index(name)]


def test_three_orthographic_views_each_move_a_joint_in_its_own_plane(editor):
    assert set(editor.canvases) == {"side", "top", "front"}
    for canvas in editor.canvases.values():
        assert canvas.isVisible() and "stifle_r" in canvas.handles
    before = _joint(editor, "stifle_r").offset
    top = editor.canvases["top"]
    start = top.handle_view_pos("stifle_r").toPoint()
    _drag(top.viewport(), start, start + QPoint(0, 30))
    after = _joint(editor, "stifle_r").offset
    assert after[1] == pytest.approx(before[1])  # the top view keeps the height
    assert abs(after[2] - before[2]) > 1e-3  # and moves sideways (depth in the side view)
    front = editor.canvases["front"]
    start = front.handle_view_pos("stifle_r").toPoint()
    _drag(front.viewport(), start, start + QPoint(0, 30))
    moved = _joint(editor, "stifle_r").offset
    assert moved[0] == pytest.approx(after[0]) and moved[1] < after[1] - 1e-3


def test_a_dropped_joint_stays_under_the_cursor(editor):
    canvas = editor.canvas
    start = canvas.handle_view_pos("head").toPoint()
    end = start + QPoint(30, -25)
    _drag(canvas.viewport(), start, end)
    assert _joint(editor, "head").offset != load_template("quadruped").joints[12].offset
    landed = canvas.handle_view_pos("head").toPoint()
    assert (landed - end).manhattanLength() <= 3  # was ~24 px off after the re-frame
    other = editor.canvases["top"].handle_view_pos("muzzle")
    editor.select("neck")
    assert editor.canvases["top"].handle_view_pos("muzzle") == other  # no re-frame either


def test_side_view_picks_the_pelvis_not_a_hip_and_clicking_again_cycles(editor):
    canvas = editor.canvas
    at = canvas.handle_view_pos("pelvis").toPoint()
    assert (canvas.handle_view_pos("hip_l").toPoint() - at).manhattanLength() <= 1
    hip = _joint(editor, "hip_l").offset
    _drag(canvas.viewport(), at, at + QPoint(0, 30))
    assert editor.selected == "pelvis"
    assert _joint(editor, "hip_l").offset == hip  # dragging the pelvis used to move hip_l
    _click(canvas.viewport(), at)
    assert editor.selected == "hip_r"
    _click(canvas.viewport(), at)
    assert editor.selected == "hip_l"


def test_mirrored_joints_move_together_unless_unlinked(qtbot, editor):
    top = editor.canvases["top"]
    left, right = _joint(editor, "stifle_l").offset, _joint(editor, "stifle_r").offset
    start = top.handle_view_pos("stifle_l").toPoint()
    _drag(top.viewport(), start, start + QPoint(25, 20))
    new_l, new_r = _joint(editor, "stifle_l").offset, _joint(editor, "stifle_r").offset
    assert new_l != left
    assert new_r == pytest.approx((new_l[0], new_l[1], -new_l[2]))
    qtbot.mouseClick(editor.mirror_link, Qt.MouseButton.LeftButton)
    assert not editor.mirror_link.isChecked()
    start = top.handle_view_pos("stifle_l").toPoint()
    _drag(top.viewport(), start, start + QPoint(15, 0))
    assert _joint(editor, "stifle_r").offset == pytest.approx(new_r)  # stays
    assert _joint(editor, "stifle_l").mirror is None and _joint(editor, "stifle_r").mirror is None
    assert right != new_r


def test_ctrl_drag_moves_a_joint_without_its_children(editor):
    canvas = editor.canvas
    child_before = _world(editor.template, "hock_r")
    knee_before = _world(editor.template, "stifle_r")
    start = canvas.handle_view_pos("stifle_r").toPoint()
    _drag(canvas.viewport(), start, start + QPoint(20, 0), Qt.KeyboardModifier.ControlModifier)
    assert not np.allclose(_world(editor.template, "stifle_r"), knee_before)
    assert np.allclose(_world(editor.template, "hock_r"), child_before)
    assert editor.session.undo_stack.undoText() == "Move joint stifle_r alone"
    start = canvas.handle_view_pos("stifle_r").toPoint()
    _drag(canvas.viewport(), start, start + QPoint(20, 0))  # plain drag: the leg follows
    assert not np.allclose(_world(editor.template, "hock_r"), child_before)


def test_shift_drag_adds_a_child_bone_named_after_its_parent(editor):
    canvas = editor.canvas
    start = canvas.handle_view_pos("head").toPoint()
    end = start + QPoint(60, -40)
    _drag(canvas.viewport(), start, end, Qt.KeyboardModifier.ShiftModifier)
    assert editor.selected == "head_1"
    assert _joint(editor, "head_1").parent == "head"
    assert (canvas.handle_view_pos("head_1").toPoint() - end).manhattanLength() <= 3
    # a drag on empty canvas adds another child of the selected joint; Add child too
    editor.select("neck")
    empty = canvas.handle_view_pos("neck").toPoint() + QPoint(0, -120)
    assert not canvas.joints_at(empty)
    _drag(canvas.viewport(), empty, empty + QPoint(40, -20))
    assert _joint(editor, "neck_1").parent == "neck"
    editor.select("neck")
    editor.add_button.click()
    assert editor.selected == "neck_2"
    assert "joint" not in editor.template.names


def test_limit_boxes_take_only_what_the_model_allows(qtbot, editor):
    """Issue 22 (7): the boxes' ranges are the model's (lower -180..0, upper 0..180), so a
    value the model always refuses cannot be typed (they used to span the circle)."""
    editor.select("stifle_r")
    form = editor.form
    view = next(v for v in form.limit_on if form.limit_on[v].isChecked())
    lo, hi = form.limit_lo[view], form.limit_hi[view]
    assert (lo.minimum(), lo.maximum(), hi.minimum(), hi.maximum()) == (-180, 0, 0, 180)
    hi.selectAll()
    qtbot.keyClicks(hi, "90")
    qtbot.keyClick(hi, Qt.Key.Key_Return)
    lo.selectAll()
    qtbot.keyClicks(lo, "-30")
    qtbot.keyClick(lo, Qt.Key.Key_Return)
    assert _joint(editor, "stifle_r").limits[view] == (-30.0, 90.0)
    steps = editor.session.undo_stack.count()
    for typed in ("45", "75"):  # a lower limit that leaves out the rest pose (0)
        lo.selectAll()
        qtbot.keyClicks(lo, typed)
        qtbot.keyClick(lo, Qt.Key.Key_Return)
        assert _joint(editor, "stifle_r").limits[view] == (-30.0, 90.0)
        assert lo.value() == -30.0 and editor.session.undo_stack.count() == steps
    hi.selectAll()
    qtbot.keyClicks(hi, "-25")  # an upper limit below the rest pose: refused as well
    qtbot.keyClick(hi, Qt.Key.Key_Return)
    assert _joint(editor, "stifle_r").limits[view] == (-30.0, 90.0)


def test_a_core_error_is_shown_whole(qtbot, editor, tmp_path, monkeypatch):
    """Issue 22 (7): "…must satisfy -180 <= min <= 0 <= max <= 180" was cut at the "<"."""
    import json

    from PySide6.QtGui import QTextDocument
    from PySide6.QtWidgets import QFileDialog

    from herdstudio.core.pose.template_json import template_to_json

    data = template_to_json(load_template("quadruped"))
    joint = next(j for j in data["joints"] if j["name"] == "stifle_r")
    joint["limits"] = [20, 90]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    monkeypatch.setattr(
        QFileDialog, "getOpenFileName", staticmethod(lambda *a, **k: (str(bad), ""))
    )
    qtbot.mouseClick(editor.open_button, Qt.MouseButton.LeftButton)
    shown = QTextDocument()
    shown.setHtml(editor.status.text())
    assert "must satisfy -180 <= min <= 0 <= max <= 180" in shown.toPlainText()


def test_a_refused_rename_puts_the_old_name_back(qtbot, editor):
    editor.select("stifle_r")
    field = editor.form.name
    field.selectAll()
    qtbot.keyClicks(field, "hock_r")  # taken
    qtbot.keyClick(field, Qt.Key.Key_Return)
    assert "already a joint" in editor.status.text()
    assert field.text() == "stifle_r"
    assert "stifle_r" in editor.template.names


def test_name_description_and_save_as_in_the_projects_templates(qtbot, editor, monkeypatch):
    from herdstudio.gui.panels import template_editor

    editor.name_edit.selectAll()
    qtbot.keyClicks(editor.name_edit, "zebra")
    qtbot.keyClick(editor.name_edit, Qt.Key.Key_Return)
    editor.description.selectAll()
    qtbot.keyClicks(editor.description, "Plains zebra, side view")
    qtbot.keyClick(editor.description, Qt.Key.Key_Return)
    assert editor.template.name == "zebra"
    assert editor.template.description == "Plains zebra, side view"
    asked = []

    def answer(parent, title, start, pattern):
        asked.append(start)
        return start, pattern

    monkeypatch.setattr(template_editor.QFileDialog, "getSaveFileName", answer)
    qtbot.mouseClick(editor.save_button, Qt.MouseButton.LeftButton)
    folder = editor.session.project.folder / "templates"
    assert asked == [str(folder / "zebra.json")]
    saved = load_template(folder / "zebra.json")
    assert saved.name == "zebra" and saved.description == "Plains zebra, side view"
    editor.session.undo_stack.undo()
    editor.session.undo_stack.undo()
    assert editor.template.name == "quadruped" and editor.name_edit.text() == "quadruped"


def test_a_joint_drag_is_one_undo_step_and_undo_redo_swap_the_template(editor):
    stack = editor.session.undo_stack
    undo, redo = stack.createUndoAction(editor), stack.createRedoAction(editor)
    loaded, steps = editor.template, stack.count()
    canvas = editor.canvas
    start = canvas.handle_view_pos("stifle_r").toPoint()
    _drag(canvas.viewport(), start, start + QPoint(25, 15))
    moved = editor.template
    assert moved is not loaded
    assert _joint(editor, "stifle_r").offset != loaded.joints[loaded.index("stifle_r")].offset
    assert stack.count() == steps + 1 and undo.text() == "Undo Move joint stifle_r"
    undo.trigger()
    assert editor.template is loaded
    assert (canvas.handle_view_pos("stifle_r").toPoint() - start).manhattanLength() <= 1
    offset = loaded.joints[loaded.index("stifle_r")].offset
    assert editor.selected == "stifle_r"
    assert [box.value() for box in editor.form.offset] == pytest.approx(offset, abs=1e-3)
    redo.trigger()
    assert editor.template is moved and editor.modified

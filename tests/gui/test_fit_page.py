"""Issue 13 (4): the fit page's shortcuts, questions, status line and drags, driven by hand."""

import pytest
from factories.shell_helpers import bone_point
from PySide6.QtCore import QPoint, Qt
from PySide6.QtTest import QTest


def _drag(widget, points) -> None:
    QTest.mousePress(widget, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, points[0])
    for point in points[1:]:
        QTest.mouseMove(widget, point)
    QTest.mouseRelease(
        widget, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, points[-1]
    )


def test_l_still_locks_after_a_joint_is_picked_and_the_button_renamed(qtbot, fitted):
    session, _runner, page = fitted
    canvas = page.canvas
    point = bone_point(canvas, "hip_r", "stifle_r")
    QTest.mouseClick(
        canvas.viewport(), Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, point
    )
    assert page.lock_button.text() == "Lock hip_r"
    QTest.keyClick(canvas.viewport(), Qt.Key.Key_L)
    assert session.project.fits["h01"].locked == ("hip_r",)
    assert page.lock_button.isChecked()
    QTest.keyClick(canvas.viewport(), Qt.Key.Key_L)
    assert session.project.fits["h01"].locked == ()


def test_the_status_line_is_visible_with_one_view(qtbot, fitted):
    _session, _runner, page = fitted
    assert not page.link_side.isVisible()  # one view: no link panel
    assert page.status.isVisible() and page.status.text().startswith("h01: IoU")
    messages = []
    page.message.connect(messages.append)
    qtbot.mouseClick(page.lock_button, Qt.MouseButton.LeftButton)  # no joint picked yet
    assert "Click a bone first" in page.status.text() and page.status.isVisible()
    assert messages and "Click a bone first" in messages[-1]


def test_a_drag_released_where_it_started_records_nothing(qtbot, fitted):
    session, _runner, page = fitted
    before, steps = session.project.fits["h01"], session.undo_stack.count()
    canvas = page.canvas
    start = bone_point(canvas, "elbow_r", "knee_r")
    out = [start + QPoint(8 * k, 0) for k in range(1, 6)]
    _drag(canvas.viewport(), [start, *out, *reversed(out), start])
    assert session.project.fits["h01"] is before
    assert session.undo_stack.count() == steps
    assert not before.locked and page.iou_label.text() == f"IoU {before.iou:.3f}"


@pytest.mark.slow
def test_fit_asks_before_replacing_a_hand_corrected_fit(qtbot, fitted):
    session, runner, page = fitted
    canvas = page.canvas
    start = bone_point(canvas, "elbow_r", "knee_r")
    _drag(canvas.viewport(), [start + QPoint(7 * k, 0) for k in range(6)])
    manual = session.project.fits["h01"]
    assert manual.manual
    asked = []
    page.ask_replace_manual = lambda sid: asked.append(sid) or False
    qtbot.mouseClick(page.fit_button, Qt.MouseButton.LeftButton)
    assert asked == ["h01"] and not runner.is_running()
    assert session.project.fits["h01"] is manual and "Kept" in page.status.text()
    page.ask_replace_manual = lambda sid: True
    with qtbot.waitSignal(runner.finished, timeout=20000):
        qtbot.mouseClick(page.fit_button, Qt.MouseButton.LeftButton)
    assert not session.project.fits["h01"].manual


@pytest.mark.slow
def test_fit_all_keeps_hand_fits_unless_asked_to_refit_them_too(qtbot, fitted):
    session, runner, page = fitted
    canvas = page.canvas
    start = bone_point(canvas, "elbow_r", "knee_r")
    _drag(canvas.viewport(), [start + QPoint(7 * k, 0) for k in range(6)])
    manual = session.project.fits["h01"]
    with qtbot.waitSignal(runner.finished, timeout=30000):
        qtbot.mouseClick(page.fit_all_button, Qt.MouseButton.LeftButton)
    assert session.project.fits["h01"] is manual
    assert {"h02", "h03"} <= set(session.project.fits)
    assert "Kept 1 hand-corrected" in page.status.text()
    with qtbot.waitSignal(runner.finished, timeout=30000):
        page.fit_all_button.menu().actions()[0].trigger()  # "Refit hand-corrected too"
    assert not session.project.fits["h01"].manual
    assert "Replaced 1 hand-corrected" in page.status.text()
    session.undo_stack.undo()
    assert session.project.fits["h01"] is manual

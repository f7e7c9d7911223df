"""Issue 13 (1): hand reorders never break the project, and Save succeeds after each."""

import json
import math
import shutil

import pytest
from factories.shell_helpers import EXAMPLE
from PySide6.QtCore import QPoint, QSettings, Qt
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication

from herdstudio.core.order import ordering
from herdstudio.core.project.disk.io import load_project
from herdstudio.gui.main_window import MainWindow
from herdstudio.gui.recovery import RecoveryStore


def _drag(widget, start: QPoint, end: QPoint, steps: int = 6) -> None:
    QTest.mousePress(widget, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, start)
    for k in range(1, steps + 1):
        QTest.mouseMove(widget, start + (end - start) * (k / steps))
    QTest.mouseRelease(widget, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, end)


def _center(strip, row: int) -> QPoint:
    return strip.visualItemRect(strip.item(row)).center()


@pytest.fixture
def gallop(qtbot, tmp_path):
    if not (EXAMPLE / "project.json").is_file():
        pytest.skip("examples/muybridge-gallop is not there")
    folder = tmp_path / "gallop"
    shutil.copytree(EXAMPLE, folder)
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    window = MainWindow(settings=settings, recovery=RecoveryStore(tmp_path / "recovery"))
    window.errors = []
    window.show_error = lambda title, message: window.errors.append((title, message))
    window.ask_save_changes = lambda: "discard"
    qtbot.addWidget(window)
    assert window.open_project(folder)
    window.show_panel("graph")
    window.show()
    qtbot.waitExposed(window)
    window.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is window, timeout=3000)
    yield window, folder
    window.runner.wait(30000)


def _recompute(qtbot, window, outcome: str = "finished") -> None:
    """Click Recompute and wait for the view's ordering job to finish (or fail)."""
    signal = getattr(window.runner, outcome)
    panel = window.panels["graph"]
    with qtbot.waitSignal(signal, timeout=60000, check_params_cb=lambda n, *_: n == "order side"):
        qtbot.mouseClick(panel.recompute_button, Qt.MouseButton.LeftButton)


def _save_and_check(qtbot, window, folder) -> None:
    """Ctrl+S saves, and the saved cycle is the one on screen, fresh and scored."""
    panel = window.panels["graph"]
    panel.strip.setFocus()
    QTest.keyClick(panel.strip, Qt.Key.Key_S, Qt.KeyboardModifier.ControlModifier)
    qtbot.waitUntil(lambda: not window.runner.is_running("save"))  # Ctrl+S writes in a worker
    assert not window.errors, window.errors
    assert not window.isWindowModified()
    saved = load_project(folder)
    cycle, shown = saved.cycles["side"], window.session.project.cycles["side"]
    assert cycle.order == shown.order == panel.strip.ids()
    assert math.isfinite(cycle.cost) and cycle.cost == pytest.approx(shown.cost)
    assert cycle.inputs == ordering.cycle_inputs(saved, "side")
    assert "Scoring" not in panel.cost_label.text()
    assert f"{shown.cost:.4f}" in panel.cost_label.text()


def test_reorders_of_the_full_gallop_cycle_score_at_once_and_save(qtbot, gallop):
    window, folder = gallop
    panel = window.panels["graph"]
    strip = panel.strip
    before = window.session.project.cycles["side"]
    assert before.kind == "full" and before.order[0] == "f01"
    # drag f01 two places right: an extreme of the cycle moves between pinned snapshots
    _drag(strip.viewport(), _center(strip, 0), _center(strip, 2) + QPoint(20, 0))
    assert not window.runner.is_running("order side")  # scored at once, no optimizer round trip
    moved = window.session.project.cycles["side"]
    assert moved.order == (*before.order[1:3], "f01", *before.order[3:])
    assert moved.kind == "full" and moved.cost > before.cost
    assert window.document.autosave()  # the 30 s autosave used to fail in this state too
    _save_and_check(qtbot, window, folder)
    # Ctrl+Right moves it once more
    strip.setCurrentRow(strip.ids().index("f01"))
    QTest.keyClick(strip, Qt.Key.Key_Right, Qt.KeyboardModifier.ControlModifier)
    assert window.session.project.cycles["side"].order.index("f01") == 3
    _save_and_check(qtbot, window, folder)
    # a recompute under that pin finds a full cycle instead of failing
    _recompute(qtbot, window)
    assert not window.errors
    _save_and_check(qtbot, window, folder)
    # one undo reverts the recompute, two more the two hand edits
    for _ in range(3):
        window.session.undo_stack.undo()
    assert window.session.project.cycles["side"] is before


def test_half_cycle_reorder_then_leaving_an_extreme_out_saves(qtbot, gallop):
    window, folder = gallop
    panel = window.panels["graph"]
    strip = panel.strip
    panel.form.cycle.setCurrentIndex(panel.form.cycle.findData("half"))
    _recompute(qtbot, window)
    half = window.session.project.cycles["side"]
    assert half.kind == "half"
    _save_and_check(qtbot, window, folder)
    # move the first extreme one place right: the new first frame becomes the extreme
    strip.setFocus()
    strip.setCurrentRow(0)
    QTest.keyClick(strip, Qt.Key.Key_Right, Qt.KeyboardModifier.ControlModifier)
    cycle = window.session.project.cycles["side"]
    assert cycle.order[:2] == (half.order[1], half.order[0])
    assert cycle.extremes == (cycle.order[0], cycle.order[-1])
    _save_and_check(qtbot, window, folder)
    # leave the last extreme out with Delete
    last = cycle.order[-1]
    strip.setCurrentRow(strip.count() - 1)
    QTest.keyClick(strip, Qt.Key.Key_Delete)
    cycle = window.session.project.cycles["side"]
    assert last not in cycle.order and cycle.extremes[1] == cycle.order[-1]
    assert window.session.project.snapshots[last].excluded and last in panel.shelf.ids()
    _save_and_check(qtbot, window, folder)
    # bring it back in at the front: its distances are still known, scored at once
    row = panel.shelf.ids().index(last)
    drop = strip.viewport().mapToGlobal(_center(strip, 0) - QPoint(30, 0))
    shelf = panel.shelf.viewport()
    _drag(shelf, _center(panel.shelf, row), shelf.mapFromGlobal(drop))
    assert window.session.project.cycles["side"].order[0] == last
    assert not window.runner.is_running("order side")
    _save_and_check(qtbot, window, folder)


def test_a_failing_recompute_keeps_the_previous_cycle_and_saves(qtbot, gallop):
    window, folder = gallop
    panel = window.panels["graph"]
    strip = panel.strip
    _drag(strip.viewport(), _center(strip, 0), _center(strip, 2) + QPoint(20, 0))
    kept = window.session.project.cycles["side"]
    # a half cycle cannot hold this pinned order (an extreme sits inside it)
    panel.form.cycle.setCurrentIndex(panel.form.cycle.findData("half"))
    _recompute(qtbot, window, "failed")
    assert window.session.project.cycles["side"] is kept
    assert "between other pinned" in panel.status.text()
    assert "Scoring" not in panel.cost_label.text()
    assert not window.errors  # shown once, in the panel (and the status bar), no dialog
    assert "between other pinned" in window.statusBar().currentMessage()
    QTest.keyClick(panel.strip, Qt.Key.Key_S, Qt.KeyboardModifier.ControlModifier)
    qtbot.waitUntil(lambda: not window.runner.is_running("save"))  # Ctrl+S writes in a worker
    assert not window.errors and not window.isWindowModified()
    data = json.loads((folder / "project.json").read_text())
    assert data["parameters"]["cycle"] == "half"
    assert load_project(folder).cycles["side"].order == kept.order

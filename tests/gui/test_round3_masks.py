"""Issue 22 (9): mask display controls on the cut panel: opacity, outline only, hide/show."""

import numpy as np
from factories.shell_helpers import one_view_project, shown_cut_panel, write_photo
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication

from herdstudio.gui.edits import add_snapshot
from herdstudio.gui.session import Session


def _mask():
    mask = np.zeros((24, 30), bool)
    mask[4:-4, 4:-4] = True
    return mask


def test_opacity_outline_and_hiding_the_masks(qtbot, tmp_path):
    session = Session(one_view_project(write_photo(tmp_path / "herd.png")))
    panel, runner = shown_cut_panel(qtbot, session, size=(1400, 700))
    panel.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is panel, timeout=3000)
    for k in range(2):
        add_snapshot(session, "side", _mask(), (10 + 60 * k, 20, 30, 24))
    controls, overlays = panel.mask_controls, panel.overlays
    first = overlays.snapshot_items("s01")
    assert first.tint.opacity() == 1.0
    controls.opacity.setFocus()
    QTest.keyClick(controls.opacity, Qt.Key.Key_PageDown)  # the slider, by keyboard
    assert controls.opacity.value() < 100
    assert first.tint.opacity() == controls.opacity.value() / 100
    assert first.label.opacity() == 1.0  # the names stay readable
    qtbot.mouseClick(controls.outline, Qt.MouseButton.LeftButton)
    assert controls.outline.isChecked()
    assert not first.tint.isVisible() and first.outline is not None and first.outline.isVisible()
    renders = overlays.renders
    qtbot.mouseClick(controls.outline, Qt.MouseButton.LeftButton)
    qtbot.mouseClick(controls.outline, Qt.MouseButton.LeftButton)
    assert overlays.renders == renders  # the outline is rendered once, then cached
    panel.snapshots.select("s01")
    panel.canvas.setFocus()
    QTest.keyClick(panel.canvas, Qt.Key.Key_V)
    assert not first.outline.isVisible() and not first.label.isVisible()
    second = overlays.snapshot_items("s02")
    assert second.outline.isVisible() and second.label.isVisible()
    assert "1" in controls.show_all.text()
    qtbot.mouseClick(controls.show_all, Qt.MouseButton.LeftButton)
    assert first.outline.isVisible() and first.label.isVisible()
    assert session.undo_stack.count() == 2  # display only: no project edits
    runner.wait(5000)

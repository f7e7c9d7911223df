"""Issue 22 (4-6): every cut tool on screen at 1400x860, Rectangle again after Accept so a
proposal click cuts, and the playback keys not eaten by a focused Speed box."""

import pytest
from factories.shell_helpers import (
    EXAMPLE,
    click,
    drag,
    line,
    shown_playback_panel,
)
from factories.synthetic_projects import two_view_project
from PySide6.QtCore import QPoint, QSettings, Qt
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QToolButton

from herdstudio.gui.main_window import MainWindow
from herdstudio.gui.recovery import RecoveryStore
from herdstudio.gui.session import Session


def _on_screen(widget, window) -> bool:
    if not widget.isVisible():
        return False
    top_left = widget.mapTo(window, QPoint(0, 0))
    return (
        top_left.x() >= 0
        and top_left.x() + widget.width() <= window.width()
        and 0 <= top_left.y() < window.height()
    )


def _button(action, window):
    shown = [
        w
        for w in action.associatedObjects()
        if isinstance(w, QToolButton) and _on_screen(w, window)
    ]
    return shown[0] if shown else None


@pytest.mark.parametrize("width", [1400, 1000])
def test_every_cut_tool_is_on_screen(qtbot, tmp_path, desktop_font, width):
    settings = QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat)
    window = MainWindow(settings=settings, recovery=RecoveryStore(tmp_path / "r"))
    qtbot.addWidget(window)
    cut = window.panels["cut"]
    with qtbot.waitSignal(cut.image_loaded, timeout=20000):
        assert window.open_project(EXAMPLE)
    window.resize(width, 860)
    window.show()
    qtbot.waitExposed(window)
    names = ("similar", "herd", "rerun", "cancel", "accept", "discard", "fit")
    actions = [*cut.tool_actions.values(), *(cut.actions_by_name[n] for n in names)]
    missing = [a.text() for a in actions if _button(a, window) is None]
    assert not missing, f"hidden at {width} px: {missing}"
    assert _on_screen(cut.size_box, window) and _on_screen(cut.view_box, window)
    herd = _button(cut.actions_by_name["herd"], window)
    assert herd.isChecked()
    qtbot.mouseClick(herd, Qt.MouseButton.LeftButton)  # the toggle works from its button
    assert not cut.controller.herd_aware and not herd.isChecked()
    window.runner.wait(20000)


def test_after_accept_the_rectangle_tool_is_back_and_a_proposal_click_cuts(qtbot, herd):
    panel, animals = herd
    x, y, w, h = animals[0][0]
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((x, y), (x + w, y + h)))
    QTest.keyClick(panel.canvas, Qt.Key.Key_1)  # a sure-foreground stroke
    assert panel.tool_name == "fg"
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((x + w * 0.4, y + h * 0.5), (x + w * 0.6, y + h * 0.5)))
    QTest.keyClick(panel.canvas, Qt.Key.Key_Return)
    assert len(panel.session.project.snapshots) == 1
    assert panel.tool_name == "rect" and panel.tool_actions["rect"].isChecked()
    with qtbot.waitSignal(panel.controller.proposals_changed, timeout=10000):
        QTest.keyClick(panel.canvas, Qt.Key.Key_S)
    bx, by, bw, bh = panel.controller.proposals[0]
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        click(panel.canvas, bx + bw / 2, by + bh / 2)
    assert panel.controller.draft is not None and panel.controller.draft.has_mask
    assert "Drag a rectangle" not in panel.status.text()


@pytest.fixture
def playback(qtbot, tmp_path):
    session = Session(two_view_project(tmp_path / "proj", 6, 4))
    panel, runner = shown_playback_panel(qtbot, session, active=True)
    yield panel
    runner.wait(30000)


def test_playback_keys_pass_through_a_focused_speed_box(qtbot, playback):
    panel, speed = playback, playback.controls.speed
    qtbot.mouseClick(speed.lineEdit(), Qt.MouseButton.LeftButton)
    assert QApplication.focusWidget() in (speed, speed.lineEdit())
    QTest.keyClick(QApplication.focusWidget(), Qt.Key.Key_O)
    qtbot.waitUntil(panel.controls.onion.isChecked, timeout=3000)  # an animated click
    assert speed.value() == 1.0 and speed.text() == "1.00×"
    qtbot.mouseClick(speed.lineEdit(), Qt.MouseButton.LeftButton)
    QTest.keyClick(QApplication.focusWidget(), Qt.Key.Key_Space)
    assert panel.playing
    QTest.keyClick(QApplication.focusWidget(), Qt.Key.Key_Space)
    assert not panel.playing
    assert speed.value() == 1.0 and speed.text() == "1.00×"
    speed.selectAll()
    QTest.keyClicks(QApplication.focusWidget(), "2")
    QTest.keyClick(QApplication.focusWidget(), Qt.Key.Key_Return)
    assert speed.value() == 2.0
    assert QApplication.focusWidget() not in (speed, speed.lineEdit())
    before = panel.current.views["side"].index
    QTest.keyClick(QApplication.focusWidget(), Qt.Key.Key_Right)
    assert panel.current.views["side"].index == before + 1

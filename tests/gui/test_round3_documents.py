"""Issue 22 (1-3): crash recovery with a project template file; unsaved template edits on
quit; undo of opening a template shows the old template as it was shown."""

import json

import numpy as np
import pytest
from factories.shell_helpers import one_view_project, shown, write_photo
from PySide6.QtCore import QPoint, QSettings, Qt
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QFileDialog

from herdstudio.core.pose.posing import view_template
from herdstudio.core.project.disk import io as project_io
from herdstudio.core.project.model import Project, Snapshot
from herdstudio.gui.main_window import MainWindow
from herdstudio.gui.panels.template_editor import TemplateEditor
from herdstudio.gui.recovery import RecoveryStore
from herdstudio.gui.session import Session

CTRL = Qt.KeyboardModifier.ControlModifier


def _snapshot(sid: str) -> Snapshot:
    mask = np.zeros((10, 12), bool)
    mask[2:8, 3:9] = True
    return Snapshot(id=sid, view="side", mask=mask, bbox=(20, 30, 12, 10))


@pytest.fixture
def saved_project(tmp_path):
    project = one_view_project(write_photo(tmp_path / "herd.png"))
    project.snapshots["s01"] = _snapshot("s01")
    folder = tmp_path / "herd.herd"
    project_io.save_project(project, folder)
    return folder


@pytest.fixture
def make_window(qtbot, tmp_path):
    made = []

    def make():
        settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
        window = MainWindow(settings=settings, recovery=RecoveryStore(tmp_path / "recovery"))
        window.errors, window.asked_template = [], []
        window.show_error = lambda title, message: window.errors.append(message)
        window.ask_restore = lambda entry: True
        window.ask_save_changes = lambda: "discard"
        window.template_answer = "discard"
        window.ask_save_template = lambda name: (
            window.asked_template.append(name) or window.template_answer
        )
        qtbot.addWidget(window)
        made.append(window)
        return window

    yield make
    for window in made:
        window.template_answer = "discard"
        window.runner.wait(10000)


def _show_template_tab(qtbot, window):
    window.resize(1400, 860)
    window.show()
    qtbot.waitExposed(window)
    window.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is window, timeout=3000)
    skeleton = window.panels["skeleton"]
    window.show_panel("skeleton")
    skeleton.tabs.setCurrentIndex(1)
    return skeleton


def _drag(widget, start: QPoint, end: QPoint) -> None:
    QTest.mousePress(widget, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, start)
    for k in range(1, 7):
        QTest.mouseMove(widget, start + (end - start) * (k / 6))
    QTest.mouseRelease(widget, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, end)


def _move_head(editor) -> tuple:
    canvas = editor.canvas
    start = canvas.handle_view_pos("head").toPoint()
    _drag(canvas.viewport(), start, start + QPoint(30, -25))
    return editor.template.joints[editor.template.index("head")].offset


def test_autosave_and_restore_with_a_project_template_file(
    qtbot, make_window, saved_project, tmp_path, monkeypatch
):
    window = make_window()
    assert window.open_project(saved_project)
    skeleton = _show_template_tab(qtbot, window)
    target = saved_project / "templates" / "horse_ear.json"
    monkeypatch.setattr(
        QFileDialog, "getSaveFileName", staticmethod(lambda *a, **k: (str(target), ""))
    )
    qtbot.mouseClick(skeleton.editor.save_button, Qt.MouseButton.LeftButton)
    assert target.is_file()
    qtbot.mouseClick(skeleton.use_button, Qt.MouseButton.LeftButton)
    assert window.session.project.views["side"].template == "templates/horse_ear.json"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the app started from another folder
    messages = []
    window.document.message.connect(messages.append)
    assert window.document.autosave(), messages
    assert not any("Autosave failed" in m for m in messages)
    copy = next((tmp_path / "recovery").glob("*/project/project.json"))
    assert "horse_ear" in copy.read_text()
    window.document.recovery.release()  # as if the window's process had died

    other = make_window()
    assert other.open_project(saved_project)
    project = other.session.project
    assert project.views["side"].template == "templates/horse_ear.json"
    assert view_template(project, "side").name == json.loads(target.read_text())["name"]
    assert other.isWindowModified() and not other.errors


def test_template_edits_are_not_lost_on_quit(qtbot, make_window, saved_project, monkeypatch):
    window = make_window()
    assert window.open_project(saved_project)
    editor = _show_template_tab(qtbot, window).editor
    editor.canvas.setFocus()
    moved = _move_head(editor)
    QTest.keyClick(window, Qt.Key.Key_S, CTRL)  # saves the project, not the template
    qtbot.waitUntil(lambda: not window.runner.is_running("save"))  # Ctrl+S writes in a worker
    assert not window.isWindowModified()
    window.template_answer = "cancel"
    QTest.keyClick(window, Qt.Key.Key_Q, CTRL)
    assert window.asked_template == ["quadruped"] and window.isVisible()
    target = saved_project / "templates" / "quadruped_long_neck.json"
    monkeypatch.setattr(
        QFileDialog, "getSaveFileName", staticmethod(lambda *a, **k: (str(target), ""))
    )
    window.template_answer = "save"
    QTest.keyClick(window, Qt.Key.Key_Q, CTRL)
    assert not window.isVisible()
    saved = json.loads(target.read_text())
    head = next(j for j in saved["joints"] if j["name"] == "head")
    assert head["offset"] == pytest.approx(list(moved))


def test_an_unedited_template_quits_without_asking(qtbot, make_window, saved_project):
    window = make_window()
    assert window.open_project(saved_project)
    _show_template_tab(qtbot, window)
    QTest.keyClick(window, Qt.Key.Key_Q, CTRL)
    assert not window.isVisible() and window.asked_template == []


def _framing(editor) -> tuple:
    transform = editor.canvas.transform()
    centre = editor.canvas.mapToScene(editor.canvas.viewport().rect().center())
    return round(transform.m11(), 4), round(centre.x(), 1), round(centre.y(), 1)


def test_undo_of_open_template_restores_combo_framing_and_status(qtbot, tmp_path):
    editor = shown(qtbot, TemplateEditor(Session(Project())), (1500, 800))
    editor.load("horse", undoable=False)
    horse = editor.template
    before = _framing(editor)
    editor.source.setFocus()
    QTest.keyClick(editor.source, Qt.Key.Key_Down)  # the user picks quadruped
    assert editor.template.name == "quadruped" and editor.source.currentText() == "quadruped"
    assert "Loaded quadruped" in editor.status.text()
    assert _framing(editor) != before
    editor.session.undo_stack.undo()
    assert editor.template is horse
    assert editor.source.currentText() == "horse"
    assert _framing(editor) == before
    assert "Loaded quadruped" not in editor.status.text()
    editor.session.undo_stack.redo()
    assert editor.source.currentText() == "quadruped"
    assert "Loaded quadruped" in editor.status.text()

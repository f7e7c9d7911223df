from pathlib import Path

import numpy as np
import pytest
from factories.shell_helpers import EXAMPLE, animal_rect, write_photo
from PySide6.QtCore import QSettings, Qt
from PySide6.QtGui import QKeySequence
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication

from herdstudio.core.project.model import Snapshot
from herdstudio.gui import dialogs
from herdstudio.gui.main_window import MainWindow
from herdstudio.gui.recovery import RecoveryStore
from herdstudio.gui.settings import recent_projects


@pytest.fixture
def make_window(qtbot, tmp_path):
    made = []

    def make(**kwargs):
        settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
        window = MainWindow(
            settings=settings, recovery=RecoveryStore(tmp_path / "recovery"), **kwargs
        )
        window.errors = []
        window.show_error = lambda title, message: window.errors.append((title, message))
        window.ask_save_changes = lambda: "discard"
        window.ask_views = lambda photos: (["side"] * len(photos), ["quadruped"] * len(photos))
        qtbot.addWidget(window)
        made.append(window)
        return window

    yield make
    for window in made:
        window.runner.wait(10000)


@pytest.fixture
def window(make_window):
    return make_window()


def new_project(qtbot, window, photo):
    cut = window.panels["cut"]
    with qtbot.waitSignal(cut.image_loaded, timeout=5000):
        assert window.new_project([photo])
    return cut


def show_active(qtbot, window):
    window.show()
    qtbot.waitExposed(window)
    window.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is window, timeout=3000)


def add_snapshot(window, sid="s01", name=""):
    mask = np.zeros((20, 30), bool)
    mask[4:16, 5:25] = True
    snapshot = Snapshot(id=sid, view="side", mask=mask, bbox=(40, 50, 30, 20), name=name)
    window.session.edit("Add", [("snapshots", sid, snapshot)])


def test_standard_shortcuts_are_bound(window):
    expected = {
        "new": "Ctrl+N",
        "open": "Ctrl+O",
        "save": "Ctrl+S",
        "save_as": "Ctrl+Shift+S",
        "undo": "Ctrl+Z",
        "redo": "Ctrl+Shift+Z",
        "export": "Ctrl+E",
        "help": "F1",
    }
    for name, keys in expected.items():
        assert QKeySequence(keys) in window.actions_by_name[name].shortcuts(), name


def test_title_marks_unsaved_changes_and_save_clears_it(qtbot, window, tmp_path):
    new_project(qtbot, window, write_photo(tmp_path / "herd.png"))
    assert not window.isWindowModified() and "Untitled" in window.windowTitle()
    add_snapshot(window)
    assert window.isWindowModified()
    assert window.document.save_as(tmp_path / "gallop.herd")
    assert not window.isWindowModified() and window.windowTitle().startswith("gallop.herd")
    window.session.undo_stack.undo()
    assert window.isWindowModified()
    assert str((tmp_path / "gallop.herd").resolve()) in recent_projects(window.settings)


def test_save_close_reopen_gives_the_same_project(qtbot, make_window, tmp_path):
    first = make_window()
    cut = new_project(qtbot, first, write_photo(tmp_path / "herd.png"))
    x, y, w, h = animal_rect()
    with qtbot.waitSignal(cut.controller.cut_finished, timeout=10000):
        cut.controller.start_rect("side", (x, y, w, h))
    sid = cut.accept()
    add_snapshot(first, "s09", name="foal")
    folder = tmp_path / "herd.herd"
    assert first.document.save_as(folder)
    saved = first.session.project
    first.close()
    second = make_window()
    assert second.open_project(folder)
    project = second.session.project
    assert list(project.snapshots) == [sid, "s09"] and project.snapshots["s09"].name == "foal"
    for key, snapshot in saved.snapshots.items():
        assert np.array_equal(project.snapshots[key].mask, snapshot.mask)
        assert project.snapshots[key].bbox == snapshot.bbox
    assert project.views["side"].axis == "side"
    assert not second.isWindowModified() and not second.errors


def test_unreadable_photo_shows_a_dialog(window, tmp_path):
    broken = tmp_path / "broken.jpg"
    broken.write_bytes(b"not a jpeg at all")
    assert not window.new_project([broken])
    assert window.errors and "broken.jpg" in window.errors[0][1]


def test_photo_that_breaks_after_saving_shows_a_dialog(qtbot, window, tmp_path):
    new_project(qtbot, window, write_photo(tmp_path / "herd.png"))
    folder = tmp_path / "p.herd"
    window.document.save_as(folder)
    (folder / "images" / "herd.png").write_bytes(b"\x89PNG truncated")
    with qtbot.waitSignal(window.runner.failed, timeout=5000):  # not another job's end
        window.panels["cut"].show_view("side")
    assert window.errors and "herd.png" in window.errors[-1][1]


def test_corrupt_project_shows_a_dialog_and_keeps_the_open_one(qtbot, window, tmp_path):
    new_project(qtbot, window, write_photo(tmp_path / "herd.png"))
    before = window.session.project
    bad = tmp_path / "bad.herd"
    bad.mkdir()
    (bad / "project.json").write_text("{ this is not json")
    assert not window.open_project(bad)
    assert window.session.project is before
    assert window.errors and "project.json" in window.errors[0][1]


def test_failed_save_keeps_the_document_dirty(qtbot, window, tmp_path):
    new_project(qtbot, window, write_photo(tmp_path / "herd.png"))
    add_snapshot(window)
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    assert not window.document.save_as(blocker)
    assert window.isWindowModified() and window.errors


def test_window_layout_is_kept_in_the_settings(qtbot, make_window):
    first = make_window()
    first.show()
    first.resize(700, 520)
    first.show_panel("playback")
    first.close()
    second = make_window()
    second.show()
    assert second.size().height() == 520 and second.tabs.currentIndex() == 3


def test_f1_opens_the_shortcuts_help(qtbot, window, monkeypatch):
    shown = []
    monkeypatch.setattr(dialogs.HelpDialog, "exec", lambda self: shown.append(self) or 0)
    show_active(qtbot, window)
    QTest.keyClick(window, Qt.Key.Key_F1)
    assert shown and "Ctrl+Shift+Z" in shown[0].findChild(dialogs.QTextBrowser).toPlainText()


def test_ctrl_z_undoes_through_the_menu_action(qtbot, window, tmp_path):
    new_project(qtbot, window, write_photo(tmp_path / "herd.png"))
    show_active(qtbot, window)
    add_snapshot(window)
    QTest.keyClick(window, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert not window.session.project.snapshots
    QTest.keyClick(
        window,
        Qt.Key.Key_Z,
        Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.ShiftModifier,
    )
    assert "s01" in window.session.project.snapshots


def test_status_bar_shows_progress_and_stop_cancels(qtbot, window):
    import time

    ran_out = []

    def slow(progress):
        for i in range(500):
            progress(i, 500)
            time.sleep(0.01)
        ran_out.append(True)  # not stopped (whatever the machine's speed)

    window.show()
    window.runner.run("distances", slow)
    qtbot.waitUntil(lambda: window.job_status.bar.maximum() == 500, timeout=3000)
    assert window.job_status.isVisible() and "Distances" in window.job_status.label.text()
    with qtbot.waitSignal(window.runner.finished, timeout=5000):
        window.job_status.stop.click()
    assert not window.job_status.isVisible() and not ran_out


@pytest.mark.skipif(not (EXAMPLE / "project.json").is_file(), reason=f"{EXAMPLE} not made yet")
def test_smoke_whole_application_on_the_example(qtbot, tmp_path, monkeypatch):
    from herdstudio.gui.app import application, open_window

    monkeypatch.setenv("HERDSTUDIO_SETTINGS", str(tmp_path / "settings.ini"))
    monkeypatch.setenv("HERDSTUDIO_RECOVERY_DIR", str(tmp_path / "recovery"))
    assert application() is not None
    window = open_window(Path(EXAMPLE), "cut")
    qtbot.addWidget(window)
    window.show()
    cut = window.panels["cut"]
    qtbot.waitUntil(lambda: cut.image is not None, timeout=10000)
    assert window.session.project.snapshots
    for key in ("graph", "skeleton", "playback"):
        window.show_panel(key)
        qtbot.wait(20)
    assert not window.grab().isNull()
    window.runner.wait(20000)


def test_views_dialog_sets_axis_and_template_in_one_undo_step(qtbot, window, tmp_path, monkeypatch):
    from herdstudio.gui.dialogs import ViewsDialog, template_preview

    new_project(qtbot, window, write_photo(tmp_path / "herd.png"))
    template = dialogs.builtin_template_names()[0]
    preview = template_preview(template, "top")
    if preview is not None:
        assert (
            preview.shape == (dialogs.PREVIEW_SIZE, dialogs.PREVIEW_SIZE) and (preview > 100).any()
        )

    def accept(dialog):
        dialog.editors[0].set_axis((0.0, 1.0, 0.0))
        dialog.editors[0].template_box.setCurrentText(template)
        return ViewsDialog.DialogCode.Accepted

    monkeypatch.setattr(ViewsDialog, "exec", accept)
    window.edit_views()
    view = window.session.project.views["side"]
    assert view.axis == (0.0, 1.0, 0.0) and view.template == template
    assert window.session.undo_stack.count() == 1
    window.session.undo_stack.undo()
    assert window.session.project.views["side"].axis == "side"

import json
import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from factories.shell_helpers import REPO, one_view_project, write_photo
from PySide6.QtCore import QSettings

from herdstudio.core.project.disk import io as project_io
from herdstudio.core.project.model import Snapshot
from herdstudio.gui.main_window import MainWindow
from herdstudio.gui.recovery import RecoveryStore


def snapshot(sid="s01", name=""):
    mask = np.zeros((10, 12), bool)
    mask[2:8, 3:9] = True
    return Snapshot(id=sid, view="side", mask=mask, bbox=(20, 30, 12, 10), name=name)


@pytest.fixture
def saved_project(tmp_path):
    project = one_view_project(write_photo(tmp_path / "herd.png"))
    project.snapshots["s01"] = snapshot()
    folder = tmp_path / "herd.herd"
    project_io.save_project(project, folder)
    return folder


@pytest.fixture
def make_window(qtbot, tmp_path):
    def make(answer=True):
        settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
        window = MainWindow(settings=settings, recovery=RecoveryStore(tmp_path / "recovery"))
        window.asked = []
        window.ask_restore = lambda entry: window.asked.append(entry) or answer
        window.errors = []
        window.show_error = lambda title, message: window.errors.append(message)
        window.ask_save_changes = lambda: "discard"
        qtbot.addWidget(window)
        return window

    return make


def test_autosave_writes_only_the_recovery_copy(qtbot, make_window, saved_project):
    window = make_window()
    assert window.open_project(saved_project)
    before = (saved_project / "project.json").read_bytes()
    assert not window.document.autosave()  # nothing unsaved: nothing written
    window.session.edit("Add", [("snapshots", "s02", snapshot("s02"))])
    assert window.document.autosave()
    assert (saved_project / "project.json").read_bytes() == before
    assert window.isWindowModified()
    copies = list((window.document.recovery.root).glob("*/project/project.json"))
    assert len(copies) == 1 and "s02" in copies[0].read_text()


def test_clean_close_leaves_no_recovery(qtbot, make_window, saved_project):
    window = make_window()
    window.open_project(saved_project)
    window.session.edit("Add", [("snapshots", "s02", snapshot("s02"))])
    window.document.autosave()
    window.close()
    assert not list(window.document.recovery.root.glob("*/recovery.json"))


@pytest.mark.slow
def test_recovery_from_a_killed_app_is_offered_and_restores_the_edits(
    qtbot, make_window, saved_project, tmp_path
):
    script = textwrap.dedent(
        f"""
        import os, signal
        import numpy as np
        from PySide6.QtWidgets import QApplication
        from herdstudio.core.project.model import Snapshot
        from herdstudio.gui.main_window import MainWindow

        app = QApplication([])
        window = MainWindow()
        assert window.document.open_project({str(saved_project)!r})
        old = window.session.project.snapshots["s01"]
        from dataclasses import replace
        window.session.edit("Rename", [("snapshots", "s01", replace(old, name="lead mare"))])
        mask = np.ones((5, 6), bool)
        new = Snapshot(id="s02", view="side", mask=mask, bbox=(1, 2, 6, 5))
        window.session.edit("Add", [("snapshots", "s02", new)])
        assert window.document.autosave()
        os.kill(os.getpid(), signal.SIGKILL)
        """
    )
    env = dict(
        os.environ,
        QT_QPA_PLATFORM="offscreen",
        HERDSTUDIO_SETTINGS=str(tmp_path / "child.ini"),
        HERDSTUDIO_RECOVERY_DIR=str(tmp_path / "recovery"),
    )
    child = subprocess.run(
        [sys.executable, "-c", script], env=env, cwd=REPO, capture_output=True, timeout=60
    )
    assert child.returncode == -signal.SIGKILL, child.stderr.decode()[-2000:]

    window = make_window(answer=True)
    assert window.open_project(saved_project)
    assert len(window.asked) == 1 and "herd.herd" in window.asked[0].describe()
    project = window.session.project
    assert project.snapshots["s01"].name == "lead mare" and "s02" in project.snapshots
    assert project.folder == saved_project.resolve() or project.folder == saved_project
    assert window.isWindowModified()  # restored edits are unsaved until saved
    assert window.document.save()
    assert "lead mare" in (saved_project / "project.json").read_text()
    assert not list((tmp_path / "recovery").glob("*/recovery.json"))
    assert not window.errors


def test_declined_recovery_is_discarded(qtbot, make_window, saved_project, tmp_path):
    writer = RecoveryStore(tmp_path / "recovery")
    project = project_io.load_project(saved_project)
    project.snapshots["s09"] = snapshot("s09")
    writer.write(project, saved_project)
    writer.release()  # its window is gone
    window = make_window(answer=False)
    window.open_project(saved_project)
    assert window.asked and "s09" not in window.session.project.snapshots
    assert not list((tmp_path / "recovery").glob("*/recovery.json"))


def test_a_live_window_s_copy_is_not_offered(qtbot, make_window, saved_project, tmp_path):
    writer = RecoveryStore(tmp_path / "recovery")
    writer.write(project_io.load_project(saved_project), saved_project)
    window = make_window()
    window.open_project(saved_project)
    assert not window.asked
    writer.release()


def test_unsaved_project_is_offered_at_start(qtbot, make_window, tmp_path):
    writer = RecoveryStore(tmp_path / "recovery")
    project = one_view_project(write_photo(tmp_path / "fresh.png"))
    project.snapshots["s01"] = snapshot(name="untitled one")
    writer.write(project, None)
    writer.release()
    meta = json.loads(next((tmp_path / "recovery").glob("*/recovery.json")).read_text())
    assert meta["original"] is None
    (tmp_path / "fresh.png").unlink()  # the photo survives in the recovery copy
    window = make_window()
    assert window.document.offer_recovery(None)
    restored = window.session.project
    assert restored.folder is None and restored.snapshots["s01"].name == "untitled one"
    assert restored.image_path("side").is_file()
    assert window.document.save_as(tmp_path / "rescued.herd")
    assert (tmp_path / "rescued.herd" / "images" / "fresh.png").is_file()

"""Issue 22 (8): opening a project shows the window at once and fills the snapshot list in
from the background (no photo is decoded on the GUI thread); Save writes in a worker, also
while the project is still loading, and never marks edits made meanwhile as saved."""

import threading

import numpy as np
import pytest
from PIL import Image
from PySide6.QtCore import QSettings

from herdstudio.core.project.disk import io as project_io
from herdstudio.core.project.model import Project, Snapshot, View
from herdstudio.gui import edits
from herdstudio.gui.main_window import MainWindow
from herdstudio.gui.panels import thumbnails
from herdstudio.gui.recovery import RecoveryStore
from herdstudio.gui.snapshot_list import CHUNK

ANIMALS = CHUNK + 4
RED = (200, 30, 30)


def _mask() -> np.ndarray:
    yy, xx = np.mgrid[-20:21, -30:31]
    return (xx / 30) ** 2 + (yy / 20) ** 2 <= 1


@pytest.fixture
def herd(tmp_path):
    """A project of ``ANIMALS`` red ellipses on a green JPEG photo, saved in a folder."""
    photo = np.full((400, 1000, 3), (60, 160, 60), np.uint8)
    project = Project(views={"side": View(id="side", image=str(tmp_path / "herd.jpg"))})
    for k in range(ANIMALS):
        x, y = 20 + 90 * k, 100 + 15 * (k % 3)
        photo[y : y + 41, x : x + 61][_mask()] = RED
        sid = f"s{k + 1:02d}"
        project.snapshots[sid] = Snapshot(id=sid, view="side", mask=_mask(), bbox=(x, y, 61, 41))
    Image.fromarray(photo).save(tmp_path / "herd.jpg", quality=95)
    folder = tmp_path / "herd.herd"
    project_io.save_project(project, folder)
    return folder


@pytest.fixture
def window(qtbot, tmp_path):
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    window = MainWindow(settings=settings, recovery=RecoveryStore(tmp_path / "recovery"))
    window.errors = []
    window.show_error = lambda title, message: window.errors.append(message)
    window.ask_save_changes = lambda: "discard"
    qtbot.addWidget(window)
    window.show()
    qtbot.waitExposed(window)
    yield window
    window.runner.wait(10000)


def _reads_on_the_gui_thread(monkeypatch) -> list[str]:
    """Every photo decode made on the GUI thread (the photo, or its thumbnail read)."""
    from herdstudio.core.project.disk import imageio

    made: list[str] = []
    original = imageio.load_image_with_info

    def load(path, **kwargs):
        if threading.current_thread() is threading.main_thread() and str(path).endswith(".jpg"):
            made.append(str(path))
        return original(path, **kwargs)

    monkeypatch.setattr(imageio, "load_image_with_info", load)
    return made


def _centre(pixmap) -> tuple[int, int, int]:
    color = pixmap.toImage().pixelColor(pixmap.width() // 2, pixmap.height() // 2)
    return color.red(), color.green(), color.blue()


def test_open_shows_the_list_at_once_and_fills_it_in_from_the_background(
    qtbot, window, herd, monkeypatch
):
    reads = _reads_on_the_gui_thread(monkeypatch)
    snapshots = window.panels["cut"].snapshots
    assert window.open_project(herd)
    # the window answers at once: every name is listed, the rest is on its way
    assert snapshots.list.count() == ANIMALS and not snapshots.is_filled
    assert window.runner.is_running(thumbnails.JOB)
    with qtbot.waitSignal(snapshots.filled, timeout=10000):
        pass
    qtbot.waitUntil(lambda: snapshots.is_filled)  # the thumbnails, from the photo read meanwhile
    assert set(snapshots.flags) == set(window.session.project.snapshots)
    for row in range(ANIMALS):
        item = snapshots.list.item(row)
        assert "px at" in item.toolTip()
        red, green, _blue = _centre(item.icon().pixmap(72))
        assert red > 150 and green < 90, item.text()  # the photo's animal, not a silhouette
    qtbot.waitUntil(lambda: window.panels["cut"].image is not None)
    window.show_panel("graph")
    window.show_panel("skeleton")
    assert not reads, reads  # no photo was decoded on the GUI thread
    assert not window.errors


def test_save_while_the_project_is_still_loading_writes_everything(qtbot, window, herd):
    assert window.open_project(herd)
    edits.rename_snapshot(window.session, "s03", "Bess")
    assert window.runner.is_running(thumbnails.JOB)  # still loading in the background
    window.actions_by_name["save"].trigger()
    qtbot.waitUntil(lambda: not window.runner.is_running("save"))
    assert not window.errors and not window.isWindowModified()
    assert project_io.load_project(herd).snapshots["s03"].name == "Bess"
    qtbot.waitUntil(lambda: not window.runner.is_running())


def test_an_edit_made_while_saving_stays_unsaved(qtbot, window, herd):
    assert window.open_project(herd)
    edits.rename_snapshot(window.session, "s01", "Ada")
    window.actions_by_name["save"].trigger()
    edits.rename_snapshot(window.session, "s02", "Bo")  # before the worker has written
    qtbot.waitUntil(lambda: not window.runner.is_running("save"))
    saved = project_io.load_project(herd)
    assert saved.snapshots["s01"].name == "Ada" and not saved.snapshots["s02"].name
    assert window.isWindowModified()  # "Bo" is not on disk: closing still asks
    window.actions_by_name["save"].trigger()
    qtbot.waitUntil(lambda: not window.runner.is_running("save"))
    assert not window.isWindowModified()
    assert project_io.load_project(herd).snapshots["s02"].name == "Bo"
    qtbot.waitUntil(lambda: not window.runner.is_running())


def test_delete_and_undo_change_only_that_item_of_the_list(qtbot, window, herd):
    assert window.open_project(herd)
    snapshots = window.panels["cut"].snapshots
    qtbot.waitUntil(lambda: snapshots.is_filled and not window.runner.is_running())
    before = [snapshots.list.item(row) for row in range(ANIMALS)]
    snapshots.select("s04")
    snapshots.actions_by_name["delete"].trigger()
    after = [snapshots.list.item(row) for row in range(ANIMALS - 1)]
    kept = before[:3] + before[4:]
    assert all(a is b for a, b in zip(after, kept, strict=True))  # the same items: none rebuilt
    window.actions_by_name["undo"].trigger()
    ids = [snapshots.list.item(row).data(0x0100) for row in range(ANIMALS)]
    assert ids == list(window.session.project.snapshots)  # back in its place
    assert snapshots.title.text() == f"Snapshots ({ANIMALS})"


def test_a_background_save_still_refuses_to_overwrite_another_programs_save(qtbot, window, herd):
    assert window.open_project(herd)
    edits.rename_snapshot(window.session, "s01", "Ada")
    text = (herd / "project.json").read_text()  # another program (`herdstudio run`) saves
    (herd / "project.json").write_text(text + "\n")
    window.actions_by_name["save"].trigger()
    qtbot.waitUntil(lambda: bool(window.errors))
    assert "another program" in window.errors[-1]
    assert window.isWindowModified()  # nothing lost: the edit is still to be saved
    qtbot.waitUntil(lambda: not window.runner.is_running())


def test_file_open_reads_the_project_in_a_worker(qtbot, window, herd, tmp_path):
    with qtbot.waitSignal(window.session.project_replaced, timeout=10000):
        assert window.open_project(herd, background=True)
        assert not window.session.project.snapshots  # returned before reading it
    assert len(window.session.project.snapshots) == ANIMALS
    assert window.windowTitle().startswith("herd.herd") and not window.errors
    broken = tmp_path / "broken.herd"
    broken.mkdir()
    (broken / "project.json").write_text("{ not json")
    before = window.session.project
    assert window.open_project(broken, background=True)
    qtbot.waitUntil(lambda: bool(window.errors))
    qtbot.waitUntil(lambda: not window.runner.is_running())
    assert len(window.errors) == 1 and window.session.project is before  # one dialog, kept
    qtbot.waitUntil(lambda: not window.runner.is_running())

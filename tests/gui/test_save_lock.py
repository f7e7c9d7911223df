"""The GUI saver takes the project lock: a save while another process writes waits, then
says who holds the folder and keeps the edits; autosave locks its recovery copy too."""

from __future__ import annotations

import os
from dataclasses import replace

import pytest
from factories.shell_helpers import write_photo
from test_main_window import add_snapshot, make_window, new_project  # noqa: F401 - a fixture

from herdstudio.core.project.disk.io import load_project, save_project
from herdstudio.core.project.disk.lock import folder_lock
from herdstudio.gui import document, recovery


@pytest.fixture
def gui(make_window):  # noqa: F811 - the imported fixture
    return make_window()


def test_a_save_while_another_process_writes_is_refused_naming_it(
    qtbot, gui, tmp_path, monkeypatch
):
    window = gui
    monkeypatch.setattr(document, "SAVE_LOCK_WAIT", 0.2)
    new_project(qtbot, window, write_photo(tmp_path / "herd.png"))
    folder = tmp_path / "herd.herd"
    assert window.document.save_as(folder)
    add_snapshot(window)
    before = (folder / "project.json").read_bytes()
    with folder_lock(folder):  # another saver (a `herdstudio run`, say) holds the folder
        assert not window.document.save()
    assert window.isWindowModified()
    title, message = window.errors[-1]
    assert title == "Cannot save the project"
    assert f"process {os.getpid()} on" in message and "try again" in message
    assert (folder / "project.json").read_bytes() == before
    assert window.document.save()  # released: saving works and keeps the edit
    assert not window.isWindowModified()
    assert "s01" in load_project(folder).snapshots


def test_autosave_takes_the_recovery_copy_s_lock(qtbot, gui, tmp_path, monkeypatch):
    window = gui
    monkeypatch.setattr(recovery, "AUTOSAVE_LOCK_WAIT", 0.1)
    new_project(qtbot, window, write_photo(tmp_path / "herd.png"))
    add_snapshot(window)
    copy = window.document.recovery.folder_for(window.document._recovery_key) / "project"
    copy.mkdir(parents=True)
    with folder_lock(copy):
        assert not window.document.autosave()  # refused, reported, nothing half-written
    assert window.document.autosave()
    assert "s01" in load_project(copy).snapshots


def test_a_save_over_another_programs_newer_save_is_refused(qtbot, gui, tmp_path):
    window = gui
    new_project(qtbot, window, write_photo(tmp_path / "herd.png"))
    folder = tmp_path / "herd.herd"
    assert window.document.save_as(folder)
    assert window.document.open_project(folder)
    add_snapshot(window)
    other = load_project(folder)  # `herdstudio run` saves results meanwhile
    other.parameters = replace(other.parameters, fps=7.0)
    save_project(other)
    before = (folder / "project.json").read_bytes()
    assert not window.document.save()
    assert "changed by another program" in window.errors[-1][1]
    assert window.isWindowModified() and (folder / "project.json").read_bytes() == before
    assert window.document.save_as(tmp_path / "mine.herd")  # the edits are kept elsewhere
    assert "s01" in load_project(tmp_path / "mine.herd").snapshots

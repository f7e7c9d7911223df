"""Two processes saving one project (the GUI and a `herdstudio run`, say) lose nothing."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
from dataclasses import replace

import pytest
from factories.project_samples import sample_project, write_photos
from saver_race import race

from herdstudio.core.errors import ProjectChangedError, ProjectLockedError
from herdstudio.core.project.disk.io import load_project, save_project
from herdstudio.core.project.disk.lock import LOCK_FILE, folder_lock


def test_two_savers_and_a_reader_lose_nothing(tmp_path):
    result = race(tmp_path, rounds=12)
    assert result["saves"] == 24, result
    assert result["saver_load_failures"] == 0, result["errors"]
    assert result["reader_load_failures"] == 0, result["errors"]
    assert result["final_loads"], result["errors"]


@pytest.fixture
def saved(tmp_path):
    project = sample_project(write_photos(tmp_path / "photos"))
    save_project(project, tmp_path / "p.herd")
    return project


def test_a_held_lock_makes_a_second_saver_wait_then_refuse_naming_the_holder(saved):
    folder = saved.folder
    before = (folder / "project.json").read_bytes()
    with folder_lock(folder):
        started = time.monotonic()
        with pytest.raises(ProjectLockedError, match=rf"process {os.getpid()} on "):
            save_project(saved, wait=0.3)
        assert time.monotonic() - started >= 0.3
    assert (folder / "project.json").read_bytes() == before
    save_project(saved, wait=0.3)  # released: the next save goes through


HOLDER = textwrap.dedent(
    """
    import sys, time
    from herdstudio.core.project.disk.lock import folder_lock
    with folder_lock(sys.argv[1]):
        print("held", flush=True)
        time.sleep(60)
    """
)


@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL")
def test_the_lock_of_a_killed_saver_is_broken(saved):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(saved.folder)],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(ProjectLockedError, match=rf"process {holder.pid} "):
            save_project(saved, wait=0.1)
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()
    assert str(holder.pid) in (saved.folder / LOCK_FILE).read_text()  # left behind...
    save_project(saved, wait=0.5)  # ...and broken: the kernel dropped the dead holder's lock
    assert (saved.folder / LOCK_FILE).read_text() == ""
    load_project(saved.folder)


def test_saving_an_idle_project_twice_leaves_the_lock_file_unchanged(saved):
    save_project(saved)
    first = (saved.folder / LOCK_FILE).read_bytes()
    save_project(saved)
    assert (saved.folder / LOCK_FILE).read_bytes() == first == b""


def test_a_loaded_project_is_not_saved_over_another_programs_save(saved):
    mine = load_project(saved.folder)  # e.g. `herdstudio run` loads...
    theirs = load_project(saved.folder)  # ...the GUI loads, edits and saves
    theirs.parameters = replace(theirs.parameters, fps=5.0)
    save_project(theirs)
    after_theirs = (saved.folder / "project.json").read_bytes()
    mine.parameters = replace(mine.parameters, points=90)
    with pytest.raises(ProjectChangedError, match="changed by another program.*nothing was saved"):
        save_project(mine)
    assert (saved.folder / "project.json").read_bytes() == after_theirs
    save_project(theirs)  # the other program keeps saving its own version: fine
    save_project(mine, overwrite_changes=True)  # asked for explicitly
    assert load_project(saved.folder).parameters.points == 90
    mine.parameters = replace(mine.parameters, points=91)
    save_project(mine)  # its own last save is what it knows now
    elsewhere = save_project(theirs, saved.folder.parent / "copy.herd")  # another folder: ok
    assert load_project(elsewhere).parameters.fps == 5.0

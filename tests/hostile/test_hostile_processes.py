"""Hostile input in real processes: FIFOs must not hang, resource limits, odd names, locks."""

from __future__ import annotations

import os
import shutil
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from factories.hostile import (
    Scene,
    assert_one_line_error,
    fifo,
    replace_with_fifo,
    run_main,
    run_process,
)
from PIL import Image

from herdstudio.core.export.folder import export_project

PROCESS_CASES: dict[str, tuple[Callable[[Scene], list], str]] = {
    "cut a FIFO photo": (
        lambda s: ["cut", fifo(s, "p.png"), "--rect", "1,1,9,9", "--out", s.tmp / "m.png"],
        "FIFO",
    ),
    "fit a FIFO mask": (lambda s: ["fit", fifo(s, "m.png"), "--template", "horse"], "FIFO"),
    "fit a FIFO template": (
        lambda s: ["fit", s.masks / "m0.png", "--template", fifo(s, "t.json")],
        "FIFO",
    ),
    "order --distances FIFO": (lambda s: ["order", "--distances", fifo(s, "D.npy")], "FIFO"),
    "order a FIFO mask": (
        lambda s: ["order", *sorted(s.masks.iterdir()), fifo(s, "m.png")],
        "FIFO",
    ),
    "new from a FIFO photo": (lambda s: ["new", fifo(s, "p.jpg"), "--out", s.tmp / "n"], "FIFO"),
    "info with a FIFO project.json": (
        lambda s: ["info", replace_with_fifo(s.project / "project.json")],
        "no such project folder",
    ),
    "import a FIFO COCO file": (
        lambda s: ["import", s.project, "--coco", fifo(s, "in.json")],
        "FIFO",
    ),
    "info with a FIFO mask": (
        lambda s: [
            "info",
            replace_with_fifo(s.project / s.document()["snapshots"][0]["mask"]).parent.parent,
        ],
        "is not a regular file",
    ),
}


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
@pytest.mark.parametrize("name", list(PROCESS_CASES))
def test_fifo_inputs_do_not_hang(scene, name):
    setup, match = PROCESS_CASES[name]
    argv = setup(scene)
    if name == "info with a FIFO project.json":
        argv = ["info", scene.project]
        match = "FIFO"
    done = run_process(argv)  # raises TimeoutExpired on a hang
    assert_one_line_error(done.returncode, done.stderr, match)


@pytest.mark.slow
@pytest.mark.skipif(sys.platform == "win32", reason="POSIX resource limits")
def test_a_file_size_limit_during_save_is_one_line_and_leaves_nothing(scene):
    import resource

    out = scene.tmp / "n.herd"
    big = scene.tmp / "big.png"
    Image.fromarray(np.random.default_rng(0).integers(0, 255, (300, 300, 3), np.uint8)).save(big)

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))

    done = run_process(["new", big, "--out", out], preexec_fn=limit)
    assert_one_line_error(done.returncode, done.stderr, r"cannot save: File too large")
    assert not [p for p in out.rglob("*") if p.is_file() and p.stat().st_size]


@pytest.mark.slow
def test_exports_of_odd_but_valid_input_succeed(scene):
    """A folder name that is not UTF-8, a FIFO where the manifest goes: export works."""
    odd = Path(os.fsdecode(bytes(scene.tmp) + b"/caf\xe9.herd"))
    shutil.copytree(scene.anim, odd)
    out = scene.tmp / "o"
    out.mkdir()
    os.mkfifo(out / ".herdstudio-export.json")
    done = run_process(["export", odd, out, "--formats", "sheet", "player"])
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    assert (out / "player.html").is_file() and (out / ".herdstudio-export.json").is_file()
    strict = {"PYTHONIOENCODING": "utf-8:strict"}  # a UTF-8 desktop locale's stdout
    done = run_process(["info", odd], env=strict)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    assert "caf\\udce9.herd: 1 view(s)" in done.stdout


def test_export_reference_project_is_exportable(scene):
    """The scene's exportable project really exports (so refusals above are about OUT)."""
    from herdstudio.core.project.disk.io import load_project

    export_project(load_project(scene.anim), scene.tmp / "ok")
    assert (scene.tmp / "ok" / "sprites.png").is_file()


def test_formats_comma_or_space_separated_as_the_help_says(scene, capsys):
    out = scene.tmp / "o"
    assert run_main(["export", scene.anim, out, "--formats", "gif,sheet", "player"]) == 0
    assert {p.name for p in out.iterdir()} >= {"preview.gif", "sprites.png", "player.html"}
    assert not (out / "preview.apng").exists()


@pytest.mark.slow
def test_a_save_while_the_folder_is_locked_waits_then_names_the_holder(scene):
    from herdstudio.core.project.disk.lock import folder_lock

    out = scene.tmp / "n.herd"
    out.mkdir()
    with folder_lock(out):  # another saver holds the folder
        done = run_process(["new", scene.photo, "--out", out])
    pattern = rf"project is being written by process {os.getpid()} on .*waited 5 s"
    assert_one_line_error(done.returncode, done.stderr, pattern)
    assert [p.name for p in out.iterdir()] == [".herdstudio.lock"]


def test_info_warns_about_a_truncated_photo(scene, capsys):
    photo = scene.project / "images" / "side_photo.jpg"
    photo.write_bytes(photo.read_bytes()[: photo.stat().st_size // 2])
    assert run_main(["info", scene.project]) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "warning: view side: " in err and "truncated" in err, err


def test_no_case_went_missing():
    assert len(PROCESS_CASES) >= 9

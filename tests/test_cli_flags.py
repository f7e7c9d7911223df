"""The flags of ``cut --project --json``, ``add`` and ``info`` are the snapshot list's
(``accept.snapshot_flags`` on the stored snapshot, its fill in its stored ``cut_rect``)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from factories.herd_synth import herd_photo
from PIL import Image

from herdstudio.cli import main
from herdstudio.core.cut.accept import FLAG_TEXT, FlagMemo
from herdstudio.core.project.disk.io import load_project


@pytest.fixture
def herd(tmp_path):
    image, animals = herd_photo(np.random.default_rng(3), count=4)
    photo = tmp_path / "herd.png"
    Image.fromarray(image).save(photo)
    project = tmp_path / "herd.herd"
    assert main(["new", str(photo), "--out", str(project)]) == 0
    return project, animals


def words_to_flags(text: str) -> tuple[str, ...]:
    return tuple(flag for flag, words in FLAG_TEXT.items() if words in text)


def info_flags(project: Path, capsys) -> dict[str, tuple[str, ...]]:
    """The ``check ID: ...`` lines of ``herdstudio info``, as flags."""
    capsys.readouterr()
    assert main(["info", str(project)]) == 0
    lines = re.findall(r"^    check (\S+): (.*)$", capsys.readouterr().out, re.MULTILINE)
    return {sid: words_to_flags(text) for sid, text in lines}


def list_flags(project: Path) -> dict[str, tuple[str, ...]]:
    """What the cut panel's snapshot list shows for the saved project."""
    loaded = load_project(project)
    return FlagMemo().flags(loaded.snapshots_of("side"), (160, 400))


def cut(project: Path, rect, capsys, *discs: str) -> dict:
    capsys.readouterr()
    args = ["cut", "--project", str(project), "--rect", ",".join(map(str, rect)), "--json"]
    assert main([*args, *discs]) == 0
    return json.loads(capsys.readouterr().out)


def head_only(rect) -> list[str]:
    """Stroke options keeping only the animal's head: a sure-foreground disc on it, and
    sure-background discs over the rest of the rectangle (they always win)."""
    x, y, w, h = rect
    head = (x + w - 15, y + 14)
    options = ["--fg", f"{head[0]},{head[1]},4"]
    for gy in range(y, y + h + 16, 16):
        for gx in range(x, x + w + 16, 16):
            if np.hypot(gx - head[0], gy - head[1]) > 22:
                options += ["--bg", f"{gx},{gy},12"]
    return options


def test_cut_add_and_info_flag_as_the_list_does(herd, tmp_path, capsys):
    project, animals = herd
    # two animals from mask files: no rectangle, their bboxes are their boxes
    files = []
    for i, (_, truth) in enumerate(animals[:2]):
        files.append(tmp_path / f"animal{i}.png")
        Image.fromarray(truth.astype(np.uint8) * 255).save(files[-1])
    capsys.readouterr()
    assert main(["add", str(project), *map(str, files)]) == 0
    printed = dict(line.split(":", 1) for line in capsys.readouterr().out.splitlines())
    listed = list_flags(project)
    assert {sid: words_to_flags(text) for sid, text in printed.items()} == listed
    assert all(s.cut_rect is None for s in load_project(project).snapshots.values())
    # the third cut down to its head: its fill is measured in its rectangle
    rect = animals[2][0]
    report = cut(project, rect, capsys, *head_only(rect))
    assert report["id"] == "s03" and "small" in report["flags"]
    assert list(load_project(project).snapshots["s03"].cut_rect) == report["rect"] == list(rect)
    listed = list_flags(project)
    assert listed["s03"] == tuple(report["flags"])
    assert info_flags(project, capsys) == {sid: f for sid, f in listed.items() if f}
    # a plain cut of the fourth: the same rule, against the three before it
    report = cut(project, animals[3][0], capsys)
    listed = list_flags(project)
    assert listed["s04"] == tuple(report["flags"])
    assert info_flags(project, capsys) == {sid: f for sid, f in listed.items() if f}

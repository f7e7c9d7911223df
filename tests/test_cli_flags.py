"""The flags of ``cut --project --json``, ``add`` and ``info`` are the snapshot list's
(``accept.snapshot_flags`` on the stored snapshot, its fill in its stored ``cut_rect``)."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from herdstudio.cli import main
from herdstudio.core.cut.accept import FLAG_TEXT, FlagMemo
from herdstudio.core.project.io import load_project

sys.path.insert(0, str(Path(__file__).parent / "core"))
from herd_synth import herd_photo  # noqa: E402


@pytest.fixture
def herd(tmp_path):
    image, animals = herd_photo(np.random.default_rng(3), count=3)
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
    return FlagMemo().flags(loaded.snapshots_of("side"), (160, 320))


def cut(project: Path, rect, capsys, *discs: str) -> dict:
    capsys.readouterr()
    args = ["cut", "--project", str(project), "--rect", ",".join(map(str, rect)), "--json"]
    assert main([*args, *discs]) == 0
    return json.loads(capsys.readouterr().out)


def test_cut_add_and_info_flag_as_the_list_does(herd, tmp_path, capsys):
    project, animals = herd
    for rect, _ in animals[:2]:
        cut(project, rect, capsys)
    x, y, w, h = animals[2][0]
    body = (f"{x + w // 2},{y + h // 2},22", f"{x + w // 3},{y + 3 * h // 4},20")
    legs = f"{x + 2 * w // 3},{y + 3 * h // 4},20"
    report = cut(project, animals[2][0], capsys, "--bg", body[0], "--bg", body[1], "--bg", legs)
    assert report["id"] == "s03" and report["flags"] == ["small"]
    stored = load_project(project).snapshots["s03"]
    assert list(stored.cut_rect) == report["rect"] == list(animals[2][0])
    listed = list_flags(project)
    assert listed["s03"] == tuple(report["flags"])
    assert info_flags(project, capsys) == {sid: f for sid, f in listed.items() if f}
    # a mask from a file has no rectangle: its bbox is its box, in add's line and in info
    truth = animals[2][1].copy()
    truth[:, : x + w // 2] = False  # the front half only
    mask = tmp_path / "front.png"
    Image.fromarray(truth.astype(np.uint8) * 255).save(mask)
    capsys.readouterr()
    assert main(["add", str(project), str(mask)]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith("s04")
    assert load_project(project).snapshots["s04"].cut_rect is None
    listed = list_flags(project)
    assert words_to_flags(line) == listed["s04"]
    assert info_flags(project, capsys) == {sid: f for sid, f in listed.items() if f}

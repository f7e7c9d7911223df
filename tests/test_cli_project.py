"""``herdstudio new`` and ``herdstudio info`` through cli.main, as a user runs them."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from herdstudio.cli import main
from herdstudio.core.project.disk.io import load_project


@pytest.fixture
def photos(tmp_path):
    paths = []
    for name, size in (("side.jpg", (90, 60)), ("top.png", (70, 50))):
        path = tmp_path / name
        Image.fromarray(np.full((size[1], size[0], 3), 120, np.uint8)).save(path)
        paths.append(path)
    return paths


def test_new_creates_a_loadable_project(tmp_path, photos, capsys):
    out = tmp_path / "gallop.herd"
    code = main(["new", *map(str, photos), "--out", str(out), "--axis", "side", "--axis", "0,1,0"])
    assert code == 0
    printed = capsys.readouterr().out
    assert "created" in printed and "90x60" in printed and "herdstudio gui" in printed
    project = load_project(out)
    assert [(v.id, v.axis, v.image) for v in project.views.values()] == [
        ("side", "side", "images/side.jpg"),
        ("view01", (0.0, 1.0, 0.0), "images/top.png"),
    ]


def test_new_with_one_template_for_all(tmp_path, photos):
    out = tmp_path / "p.herd"
    assert main(["new", *map(str, photos), "--out", str(out), "--template", "bird"]) == 0
    assert {v.template for v in load_project(out).views.values()} == {"bird"}


def test_info_summarizes(tmp_path, photos, capsys):
    out = tmp_path / "p.herd"
    main(["new", str(photos[0]), "--out", str(out)])
    capsys.readouterr()
    assert main(["info", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "1 view(s), 0 snapshot(s)" in printed and "view side" in printed
    assert "no results computed yet" in printed


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--axis", "diagonal"], "unknown axis 'diagonal'"),
        (["--axis", "side", "--axis", "top"], "2 axes given for 1 photo"),
    ],
)
def test_new_errors_are_one_line_and_exit_2(tmp_path, photos, capsys, args, message):
    code = main(["new", str(photos[0]), "--out", str(tmp_path / "x.herd"), *args])
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1
    assert not (tmp_path / "x.herd").exists()


def test_new_refuses_to_overwrite(tmp_path, photos, capsys):
    out = tmp_path / "p.herd"
    assert main(["new", str(photos[0]), "--out", str(out)]) == 0
    before = (out / "project.json").read_bytes()
    capsys.readouterr()
    assert main(["new", str(photos[1]), "--out", str(out)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert (out / "project.json").read_bytes() == before


def test_new_with_a_non_image(tmp_path, capsys):
    fake = tmp_path / "fake.png"
    fake.write_text("hello")
    assert main(["new", str(fake), "--out", str(tmp_path / "p.herd")]) == 2
    assert "fake.png: not an image" in capsys.readouterr().err


def test_info_on_a_damaged_project(tmp_path, photos, capsys):
    out = tmp_path / "p.herd"
    main(["new", str(photos[0]), "--out", str(out)])
    document = json.loads((out / "project.json").read_text())
    document["schema_version"] = 7
    (out / "project.json").write_text(json.dumps(document))
    capsys.readouterr()
    assert main(["info", str(out)]) == 2
    err = capsys.readouterr().err
    assert "newer herdstudio" in err and "project.json" in err and err.count("\n") == 1


def test_console_script_runs(tmp_path, photos):
    """The installed entry point, in a fresh process."""
    out = tmp_path / "p.herd"
    result = subprocess.run(
        [sys.executable, "-m", "herdstudio", "new", str(photos[0]), "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    result = subprocess.run(
        [sys.executable, "-m", "herdstudio", "info", str(tmp_path / "missing.herd")],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and "no such project folder" in result.stderr

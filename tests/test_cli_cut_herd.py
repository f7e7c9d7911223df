"""``herdstudio cut --project`` with several boxes (``--rects``, ``--all-proposals``) and a
rectangle whose animal an earlier cut took, through cli.main as a user runs them."""

from __future__ import annotations

import json

import pytest
from factories.herd_synth import CALF_RECT, LEFT_RECT, in_photo, two_touching
from PIL import Image

from herdstudio.cli import main
from herdstudio.core.pose.render import iou
from herdstudio.core.project.disk.io import load_project


def text(rect) -> str:
    return ",".join(str(v) for v in rect)


@pytest.fixture
def pair(tmp_path):
    image, truth = two_touching()
    photo = tmp_path / "pair.png"
    Image.fromarray(image).save(photo)
    project = tmp_path / "pair.herd"
    assert main(["new", str(photo), "--out", str(project)]) == 0
    return project, truth


def test_a_rectangle_whose_animal_an_earlier_cut_took_is_not_refused(pair, capsys):
    project, truth = pair
    assert main(["cut", "--project", str(project), "--rect", text(LEFT_RECT)]) == 0
    before = in_photo(load_project(project).snapshots["s01"], truth.shape)
    assert iou(before, truth > 0) > 0.95  # the cow's cut took the calf
    capsys.readouterr()
    assert main(["cut", "--project", str(project), "--rect", text(CALF_RECT)]) == 0
    out = capsys.readouterr()
    assert out.out.strip() == "s02" and "s01 gave back" in out.err
    snapshots = load_project(project).snapshots
    cow, calf = in_photo(snapshots["s01"], truth.shape), in_photo(snapshots["s02"], truth.shape)
    assert iou(cow, truth == 1) > 0.9 and iou(calf, truth == 2) > 0.9


def test_rects_file_cuts_every_box_together(pair, tmp_path, capsys):
    project, truth = pair
    boxes = tmp_path / "boxes.txt"
    boxes.write_text(f"# cow, then calf\n{text(LEFT_RECT)}\n{text(CALF_RECT)}\n")
    capsys.readouterr()
    assert main(["cut", "--project", str(project), "--rects", str(boxes), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [row["id"] for row in report["added"]] == ["s01", "s02"]
    snapshots = load_project(project).snapshots
    cow, calf = in_photo(snapshots["s01"], truth.shape), in_photo(snapshots["s02"], truth.shape)
    assert iou(cow, truth == 1) > 0.9 and iou(calf, truth == 2) > 0.9
    assert not (cow & calf).any()
    assert snapshots["s01"].cut_rect == LEFT_RECT


@pytest.mark.parametrize(
    ("content", "words"),
    [
        ("1,2,3\n", "box 1"),
        ("[[1, 2, 3, 4], [5, 6, 0, 4]]", "box 2"),
        ("# nothing\n", "no box"),
    ],
)
def test_a_bad_rects_file_is_one_line_and_exit_2(pair, tmp_path, capsys, content, words):
    project, _ = pair
    boxes = tmp_path / "boxes.txt"
    boxes.write_text(content)
    capsys.readouterr()
    assert main(["cut", "--project", str(project), "--rects", str(boxes)]) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1
    assert not load_project(project).snapshots


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--all-proposals"], "accept one cut first"),
        (["--rects", "missing.txt"], "cannot read"),
        (["--rect", "1,1,9,9", "--all-proposals"], "give one of"),
        ([], "give one of"),
        (["--rects", "boxes.txt", "--overlay", "o.png"], "takes no discs, --out or --overlay"),
        (["--rects", "boxes.txt", "--engine", "sam"], "one --rect at a time"),
    ],
)
def test_refusals(pair, capsys, args, words):
    project, _ = pair
    capsys.readouterr()
    assert main(["cut", "--project", str(project), *args]) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1

"""``herdstudio cut --engine sam --model PATH`` on test-built ONNX models, as a user runs it."""

from __future__ import annotations

import numpy as np
import pytest
from factories.sam_synth import bright_pair, write_models
from PIL import Image

from herdstudio.cli import main
from herdstudio.core.project.disk.io import load_project


@pytest.fixture
def photo(tmp_path):
    image, labels = bright_pair()
    path = tmp_path / "pair.png"
    Image.fromarray(image).save(path)
    return path, labels


def test_sam_cuts_into_a_project_and_keeps_the_accepted_animal(photo, tmp_path, capsys):
    path, labels = photo
    model = write_models(tmp_path / "sam")
    project = tmp_path / "pair.herd"
    assert main(["new", str(path), "--out", str(project)]) == 0
    sam = ["--engine", "sam", "--model", str(model)]
    assert main(["cut", "--project", str(project), "--rect", "20,25,105,72", *sam]) == 0
    assert main(["cut", "--project", str(project), "--rect", "15,20,215,85", *sam]) == 0
    snapshots = load_project(project).snapshots
    canvas = np.zeros(labels.shape, np.uint8)
    for value, snapshot in enumerate(snapshots.values(), start=1):
        x, y, w, h = snapshot.bbox
        assert not canvas[y : y + h, x : x + w][snapshot.mask].any()  # no pixel twice
        canvas[y : y + h, x : x + w][snapshot.mask] = value
    agree = (canvas == labels) & (labels > 0)
    assert agree.sum() > 0.85 * (labels > 0).sum()


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--engine", "sam"], "needs --model"),
        (["--engine", "sam", "--model", "nowhere"], "give the folder"),
        (["--engine", "sam", "--model", "x/sam_decoder.onnx"], "no such file"),
        (["--model", "m.onnx"], "is for --engine sam"),
    ],
)
def test_a_missing_or_wrong_model_is_one_line_and_exit_2(photo, tmp_path, capsys, extra, words):
    path, _ = photo
    out = tmp_path / "mask.png"
    capsys.readouterr()
    code = main(["cut", str(path), "--rect", "20,25,105,72", "--out", str(out), *extra])
    err = capsys.readouterr().err
    assert code == 2 and words in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_a_broken_model_file_is_one_line_and_exit_2(photo, tmp_path, capsys):
    path, _ = photo
    model = write_models(tmp_path / "sam")
    (model / "tiny_encoder.onnx").write_bytes(b"\x00garbage")
    capsys.readouterr()
    args = ["cut", str(path), "--rect", "20,25,105,72", "--out", str(tmp_path / "m.png")]
    assert main([*args, "--engine", "sam", "--model", str(model)]) == 2
    err = capsys.readouterr().err
    assert "not an ONNX model" in err and len(err.strip().splitlines()) == 1

"""``herdstudio cut`` through cli.main, as a user runs it."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
from PIL import Image

from herdstudio.cli import main

RECT = (28, 25, 106, 72)


def animal_photo(rng):
    """A 160x120 brown ellipse-and-head 'animal' on green grass, and its mask."""
    truth = np.zeros((120, 160), np.uint8)
    cv2.ellipse(truth, (80, 60), (40, 20), 0, 0, 360, 1, -1)
    cv2.circle(truth, (40, 40), 12, 1, -1)
    grass = rng.normal((70, 140, 60), 18, (120, 160, 3))
    fur = rng.normal((140, 90, 50), 12, (120, 160, 3))
    image = np.clip(np.where(truth[..., None] == 1, fur, grass), 0, 255).astype(np.uint8)
    return image, truth.astype(bool)


def iou(a, b):
    return (a & b).sum() / (a | b).sum()


@pytest.fixture
def photo(tmp_path, rng):
    image, truth = animal_photo(rng)
    path = tmp_path / "herd.png"
    Image.fromarray(image).save(path)
    return path, truth


def rect_arg(rect=RECT):
    return ",".join(str(v) for v in rect)


def test_cut_writes_a_photo_sized_0_255_mask(tmp_path, photo, capsys):
    path, truth = photo
    out = tmp_path / "mask.png"
    assert main(["cut", str(path), "--rect", rect_arg(), "--out", str(out)]) == 0
    saved = np.asarray(Image.open(out))
    assert saved.shape == truth.shape and saved.dtype == np.uint8
    assert set(np.unique(saved)) == {0, 255}
    assert iou(saved == 255, truth) > 0.95
    printed = capsys.readouterr().out
    assert f"{out}: 160x120 mask, animal at x=" in printed


def test_crop_and_json(tmp_path, photo, capsys):
    path, truth = photo
    out = tmp_path / "crop.png"
    code = main(["cut", str(path), "--rect", rect_arg(), "--out", str(out), "--crop", "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    x, y, w, h = summary["bbox"]
    saved = np.asarray(Image.open(out))
    assert saved.shape == (h, w) and summary["cropped"] and summary["size"] == [160, 120]
    assert summary["area"] == int((saved == 255).sum())


def test_discs_apply_in_the_order_given(tmp_path, photo):
    path, _ = photo
    out = tmp_path / "m.png"
    spot = "40,40,8"  # the animal's head
    assert (
        main(
            ["cut", str(path), "--rect", rect_arg(), "--fg", spot, "--bg", spot, "--out", str(out)]
        )
        == 0
    )
    assert not np.asarray(Image.open(out))[40, 40]
    assert (
        main(
            [
                "cut",
                str(path),
                "--rect",
                rect_arg(),
                "--bg",
                spot,
                "--fg",
                spot,
                "--probable-bg",
                "60,92,2",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert np.asarray(Image.open(out))[40, 40] == 255


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--rect", "1,2,3"], "--rect '1,2,3': use X,Y,W,H"),
        (["--rect", "10,10,0,5"], "width and height must be positive"),
        (["--rect", "500,500,20,20"], "lies outside the 160x120 photo"),
        (["--rect", rect_arg(), "--fg", "1,2"], "--fg '1,2': use X,Y,R"),
        (["--rect", rect_arg(), "--bg", "1,2,-3"], "the radius R must be positive"),
        (["--rect", rect_arg(), "--iterations", "0"], "--iterations 0: use 1 or more"),
    ],
)
def test_user_errors_are_one_line_and_exit_2(tmp_path, photo, capsys, args, message):
    path, _ = photo
    out = tmp_path / "m.png"
    assert main(["cut", str(path), *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("herdstudio cut: error:") and message in err
    assert err.count("\n") == 1 and not out.exists()


def test_missing_photo_and_unwritable_output(tmp_path, photo, capsys):
    path, _ = photo
    assert (
        main(
            [
                "cut",
                str(tmp_path / "nope.jpg"),
                "--rect",
                rect_arg(),
                "--out",
                str(tmp_path / "m.png"),
            ]
        )
        == 2
    )
    assert "nope.jpg" in capsys.readouterr().err
    bad = tmp_path / "missing-folder" / "m.png"
    assert main(["cut", str(path), "--rect", rect_arg(), "--out", str(bad)]) == 2
    assert "cannot write" in capsys.readouterr().err


def test_help_states_the_library_default(capsys):
    from herdstudio.core.cut.segmentation import DEFAULT_MAX_SIDE

    with pytest.raises(SystemExit):
        main(["cut", "--help"])
    assert f"default {DEFAULT_MAX_SIDE}" in " ".join(capsys.readouterr().out.split())

"""``herdstudio distances`` and ``herdstudio order``: outputs, options, and bad input."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from PIL import Image

from herdstudio.cli import main
from herdstudio.core.project.disk.imageio import save_mask
from herdstudio.core.project.disk.io import new_project, save_project
from herdstudio.core.project.model import OrderingConstraints, Snapshot


def ellipse(a: int, b: int, size: tuple[int, int] = (90, 130)) -> np.ndarray:
    mask = np.zeros(size, dtype=np.uint8)
    cv2.ellipse(mask, (size[1] // 2, size[0] // 2), (a, b), 0, 0, 360, 1, -1)
    return mask.astype(bool)


@pytest.fixture
def masks(tmp_path: Path) -> Path:
    """Six ellipses of growing height, saved under shuffled names."""
    folder = tmp_path / "masks"
    folder.mkdir()
    for name, b in zip("dbfaec", (8, 14, 20, 26, 32, 38), strict=True):
        save_mask(folder / f"{name}.png", ellipse(50, b))
    return folder


def run(*args: str) -> int:
    return main([str(a) for a in args])


def test_distances_writes_a_symmetric_matrix(masks, tmp_path, capsys):
    out = tmp_path / "D.npy"
    assert run("distances", masks, "--out", out, "--points", 60) == 0
    matrix = np.load(out, allow_pickle=False)
    assert matrix.shape == (6, 6) and np.allclose(matrix, matrix.T)
    printed = capsys.readouterr().out
    assert "6 x 6 distances (herdstudio, 60 points, hellinger)" in printed
    assert printed.index("a.png") < printed.index("b.png")  # rows in name order


def test_order_json_names_the_files(masks, capsys):
    assert run("order", masks, "--json", "--cycle", "half") == 0
    result = json.loads(capsys.readouterr().out)
    assert set(result) == {"order", "cycle", "cost", "outliers", "extremes", "quality"}
    assert result["cycle"] == "half" and isinstance(result["cost"], float)
    names = [Path(p).stem for p in result["order"]]
    assert names in (list("dbfaec"), list("ceafbd"))
    assert [Path(p).stem for p in result["extremes"]] in (["d", "c"], ["c", "d"])
    assert result["outliers"] == []


def test_order_text_output(masks, capsys):
    assert run("order", masks) == 0
    out = capsys.readouterr().out
    assert out.startswith("half cycle of 6 of 6 snapshots: cost ")
    assert "outliers: none" in out and out.count(".png") >= 8


def test_order_a_distance_matrix(tmp_path, capsys):
    x = np.array([0.0, 3.0, 1.0, 4.0, 2.0])
    path = tmp_path / "D.npy"
    np.save(path, np.abs(x[:, None] - x[None]))
    assert run("order", "--distances", path, "--json", "--seed", 3) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["order"] == ["0", "2", "4", "1", "3"] and result["cycle"] == "half"


def test_gif_masks_and_single_files(tmp_path, capsys):
    files = []
    for i, b in enumerate((10, 20, 30, 40)):
        path = tmp_path / f"m{i}.gif"
        Image.fromarray(ellipse(50, b).astype(np.uint8) * 255).convert("P").save(path)
        files.append(path)
    assert run("order", *files, "--json") == 0
    result = json.loads(capsys.readouterr().out)
    assert len(result["order"]) + len(result["outliers"]) <= 4 and len(result["order"]) >= 3


def test_a_mask_in_pieces_is_ordered_with_all_its_pieces_and_no_warning(masks, capsys):
    split = ellipse(50, 20)
    split[:, 60:63] = False  # an occluder's branch across the body: two big pieces
    save_mask(masks / "g.png", split)
    assert run("order", masks, "--json") == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["order"]
    assert "warning" not in captured.err and ".py:" not in captured.err


def test_a_core_warning_is_one_line_without_a_source_path(masks, capsys, monkeypatch):
    import warnings

    from herdstudio.commands import ordering

    def warning_matrix(*args, **kwargs):
        warnings.warn("g.png: something to look at", UserWarning, stacklevel=1)
        return original(*args, **kwargs)

    original = ordering.distance_matrix
    monkeypatch.setattr(ordering, "distance_matrix", warning_matrix)
    assert run("order", masks, "--json") == 0
    err = capsys.readouterr().err
    assert err.strip() == "herdstudio order: warning: g.png: something to look at"


def test_order_a_project_folder(tmp_path, capsys):
    photo = tmp_path / "photo.png"
    Image.fromarray(np.full((100, 600, 3), 200, np.uint8)).save(photo)
    project = new_project([photo])
    view = next(iter(project.views))
    for i, b in enumerate((10, 16, 22, 28, 34)):
        mask = ellipse(50, b, size=(80, 110))
        project.snapshots[f"s{i}"] = Snapshot(f"s{i}", view, mask, (110 * i, 10, 110, 80))
    project.constraints[view] = OrderingConstraints(extremes=("s4", "s0"))
    folder = save_project(project, tmp_path / "p.herd")
    assert run("order", folder, "--json") == 0
    result = json.loads(capsys.readouterr().out)
    assert result["order"] == ["s4", "s3", "s2", "s1", "s0"] and result["extremes"] == ["s4", "s0"]
    assert run("order", folder) == 0
    assert "order: s4 s3 s2 s1 s0" in capsys.readouterr().out


def test_a_project_keeps_its_parameters_unless_overridden(tmp_path, capsys):
    photo = tmp_path / "photo.png"
    Image.fromarray(np.full((100, 600, 3), 200, np.uint8)).save(photo)
    project = new_project([photo])
    view = next(iter(project.views))
    for i, b in enumerate((10, 16, 22, 28, 34)):
        mask = ellipse(50, b, size=(80, 110))
        project.snapshots[f"s{i}"] = Snapshot(f"s{i}", view, mask, (110 * i, 10, 110, 80))
    project.parameters = replace(project.parameters, cycle="full", shape_cost="hellinger")
    folder = save_project(project, tmp_path / "p.herd")
    assert run("order", folder, "--json") == 0
    assert json.loads(capsys.readouterr().out)["cycle"] == "full"
    assert run("order", folder, "--json", "--cycle", "half") == 0
    assert json.loads(capsys.readouterr().out)["cycle"] == "half"


# --- bad input: one line on stderr, exit code 2 ------------------------------------


def fails(capsys, *args: str, match: str) -> None:
    assert run(*args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and match in err, err


def test_too_few_masks(masks, capsys):
    fails(capsys, "order", masks / "a.png", masks / "b.png", match="at least 3 masks")


def test_an_empty_or_tiny_mask(masks, capsys):
    save_mask(masks / "empty.png", np.zeros((20, 20), bool))
    fails(capsys, "order", masks, match="empty.png: the mask is empty")
    (masks / "empty.png").unlink()
    tiny = np.zeros((20, 20), bool)
    tiny[5:7, 5:7] = True
    save_mask(masks / "tiny.png", tiny)
    fails(
        capsys,
        "distances",
        masks,
        "--out",
        masks / "D.npy",
        match="tiny.png: the mask is too small",
    )


def test_identical_masks(masks, tmp_path, capsys):
    for name in "xyz":
        shutil.copy(masks / "a.png", tmp_path / f"{name}.png")
    fails(
        capsys,
        "order",
        *(tmp_path / f"{n}.png" for n in "xyz"),
        match="all snapshots are identical",
    )


@pytest.mark.parametrize(
    "matrix, match",
    [
        (np.zeros((3, 4)), "must be square"),
        (np.array([[0, 1, 2], [1, 0, 1], [5, 1, 0]], float), "not symmetric"),
        (np.array([[0, np.inf, 1], [np.inf, 0, 1], [1, 1, 0]]), "NaN or infinite"),
        (np.zeros(4), "must be square"),
    ],
)
def test_bad_matrices(tmp_path, capsys, matrix, match):
    path = tmp_path / "D.npy"
    np.save(path, matrix)
    fails(capsys, "order", "--distances", path, match=match)


def test_unreadable_inputs(tmp_path, masks, capsys):
    fails(capsys, "order", tmp_path / "nope", match="no such file or folder")
    (tmp_path / "D.npy").write_text("not numpy")
    fails(capsys, "order", "--distances", tmp_path / "D.npy", match="not a .npy array file")
    fails(capsys, "order", masks, "--distances", tmp_path / "D.npy", match="not both")
    fails(capsys, "order", match="give MASKS")
    empty = tmp_path / "empty"
    empty.mkdir()
    fails(capsys, "order", empty, match="holds no .png or .gif mask")
    (tmp_path / "junk.png").write_text("no image")
    fails(capsys, "order", masks, tmp_path / "junk.png", match="junk.png")


def test_argparse_errors_exit_2(masks):
    with pytest.raises(SystemExit) as stop:
        run("order", masks, "--cycle", "sideways")
    assert stop.value.code == 2
    with pytest.raises(SystemExit) as stop:
        run("distances", masks, "--out", "D.npy", "--points", 1)
    assert stop.value.code == 2


def test_no_traceback_from_the_real_command(tmp_path):
    path = tmp_path / "D.npy"
    np.save(path, np.zeros((4, 4)))
    done = subprocess.run(
        [sys.executable, "-m", "herdstudio", "order", "--distances", str(path)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.strip().startswith("herdstudio order: error: all snapshots are identical")

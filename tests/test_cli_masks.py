"""``cut --project``, ``add``, ``import --coco``, ``export-masks`` and the refusals of
``new`` and ``run``, through cli.main as a user runs them."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from factories.herd_synth import herd_photo
from PIL import Image

from herdstudio.cli import main
from herdstudio.core.project.disk.io import load_project


def digest(folder: Path) -> dict[str, str]:
    """Every file of a folder and its content hash (byte-identity check)."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture
def herd(tmp_path):
    image, animals = herd_photo(np.random.default_rng(3), count=3)
    photo = tmp_path / "herd.png"
    Image.fromarray(image).save(photo)
    project = tmp_path / "herd.herd"
    assert main(["new", str(photo), "--out", str(project)]) == 0
    return photo, project, animals


def rect_text(rect):
    return ",".join(str(v) for v in rect)


def test_cut_into_a_project_adds_a_snapshot_and_prints_its_id(herd, capsys):
    _, project, animals = herd
    capsys.readouterr()
    assert main(["cut", "--project", str(project), "--rect", rect_text(animals[0][0])]) == 0
    out = capsys.readouterr()
    assert out.out.strip() == "s01" and "added s01" in out.err
    assert (
        main(
            [
                "cut",
                "--project",
                str(project),
                "--rect",
                rect_text(animals[1][0]),
                "--name",
                "b",
                "--json",
            ]
        )
        == 0
    )
    report = json.loads(capsys.readouterr().out)
    assert report["id"] == "s02" and set(report) >= {"bbox", "area", "pieces", "flags"}
    loaded = load_project(project)
    assert list(loaded.snapshots) == ["s01", "s02"] and loaded.snapshots["s02"].name == "b"
    first, second = (loaded.snapshots[i] for i in ("s01", "s02"))
    full = np.zeros((160, 320), bool)
    x, y, w, h = first.bbox
    full[y : y + h, x : x + w] = first.mask
    x, y, w, h = second.bbox
    assert not (full[y : y + h, x : x + w] & second.mask).any()  # herd-aware: no overlap


def test_cut_overlay_without_project(herd, tmp_path):
    photo, _, animals = herd
    overlay = tmp_path / "overlay.png"
    mask = tmp_path / "mask.png"
    args = ["cut", str(photo), "--rect", rect_text(animals[0][0]), "--out", str(mask)]
    assert main([*args, "--overlay", str(overlay)]) == 0
    assert np.asarray(Image.open(overlay)).shape == (160, 320, 3)


def coco_file(path: Path, animals, *, polygons: bool) -> None:
    """A COCO instances JSON of the synthetic herd (RLE, or polygons from contours)."""
    import cv2
    from pycocotools import mask as rle

    anns = []
    for i, (_, truth) in enumerate(animals, start=1):
        if polygons:
            contours, _ = cv2.findContours(
                truth.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE
            )
            seg = [(c.reshape(-1, 2) + 0.5).ravel().tolist() for c in contours if len(c) > 2]
        else:
            code = rle.encode(np.asfortranarray(truth.astype(np.uint8)))
            seg = {"size": list(truth.shape), "counts": code["counts"].decode()}
        anns.append(
            {
                "id": i,
                "image_id": 7,
                "category_id": 22,
                "segmentation": seg,
                "iscrowd": 0,
                "bbox": [0, 0, 1, 1],
                "area": int(truth.sum()),
            }
        )
    doc = {
        "images": [{"id": 7, "file_name": "herd.png", "width": 320, "height": 160}],
        "annotations": anns,
        "categories": [{"id": 22, "name": "elephant"}],
    }
    path.write_text(json.dumps(doc))


def decoded(path: Path) -> list[np.ndarray]:
    import contextlib
    import io

    from pycocotools.coco import COCO

    from herdstudio.core.project.coco import quiet_pycocotools

    with contextlib.redirect_stdout(io.StringIO()), quiet_pycocotools():
        coco = COCO(str(path))
        return [coco.annToMask(a).astype(bool) for a in coco.dataset["annotations"]]


def test_coco_in_project_coco_out_gives_the_same_masks(herd, tmp_path):
    _, project, animals = herd
    source = tmp_path / "in.json"
    coco_file(source, animals, polygons=False)
    assert main(["import", str(project), "--coco", str(source), "--category", "elephant"]) == 0
    assert len(load_project(project).snapshots) == 3
    out = tmp_path / "out.json"
    assert main(["export-masks", str(project), str(out), "--format", "coco"]) == 0
    for a, b in zip(decoded(source), decoded(out), strict=True):
        assert np.array_equal(a, b)
    folder = tmp_path / "pngs"
    assert main(["export-masks", str(project), str(folder)]) == 0
    pngs = sorted(folder.glob("*.png"))
    assert len(pngs) == 3
    assert np.array_equal(np.asarray(Image.open(pngs[0])) > 127, animals[0][1])


def test_import_polygons_by_file_name_and_add_pngs(herd, tmp_path):
    _, project, animals = herd
    source = tmp_path / "poly.json"
    coco_file(source, animals[:1], polygons=True)
    assert main(["import", str(project), "--coco", str(source)]) == 0
    snapshot = load_project(project).snapshots["s01"]
    x, y, w, h = snapshot.bbox
    truth = animals[0][1][y : y + h, x : x + w]
    assert (snapshot.mask & truth).sum() / (snapshot.mask | truth).sum() > 0.9
    mask = tmp_path / "m.png"
    rgba = np.zeros((160, 320, 4), np.uint8)
    rgba[..., 3] = animals[1][1] * 255
    Image.fromarray(rgba).save(mask)
    assert main(["add", str(project), str(mask), "--name", "second"]) == 0
    added = load_project(project).snapshots["s02"]
    assert added.name == "second" and added.mask.sum() == animals[1][1].sum()


def refused(capsys, argv, *, folder: Path | None, words: str) -> None:
    before = digest(folder) if folder is not None else None
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and words in err, err
    if folder is not None:
        assert digest(folder) == before


def test_bad_inputs_exit_2_with_one_line_and_leave_the_project_alone(herd, tmp_path, capsys):
    photo, project, animals = herd
    source = tmp_path / "in.json"
    coco_file(source, animals, polygons=False)
    refused(
        capsys,
        ["import", str(project), "--coco", str(source), "--image-id", "99"],
        folder=project,
        words="no image with id 99",
    )
    small = tmp_path / "small.png"
    Image.fromarray(np.full((10, 20), 255, np.uint8)).save(small)
    refused(capsys, ["add", str(project), str(small)], folder=project, words="20x10")
    refused(
        capsys,
        ["cut", "--project", str(project), "--rect", "400,10,30,30"],
        folder=project,
        words="outside the 320x160 photo",
    )
    refused(capsys, ["run", str(project)], folder=project, words="no snapshots")
    mask = tmp_path / "mask.png"
    Image.fromarray(animals[0][1].astype(np.uint8) * 255).save(mask)
    refused(
        capsys,
        ["new", str(photo), str(mask), "--out", str(tmp_path / "x.herd")],
        folder=None,
        words="herdstudio add",
    )
    assert not (tmp_path / "x.herd").exists()


def test_propose_after_one_cut(herd, capsys):
    _, project, animals = herd
    refused(capsys, ["propose", str(project)], folder=project, words="cut one animal first")
    source = project.parent / "one.json"
    coco_file(source, animals[:1], polygons=False)
    assert main(["import", str(project), "--coco", str(source)]) == 0
    capsys.readouterr()
    assert main(["propose", str(project), "--json"]) == 0
    found = json.loads(capsys.readouterr().out)["proposals"]
    assert found and all(len(p["bbox"]) == 4 for p in found)
    first = animals[0][0]
    assert all(p["bbox"][0] > first[0] + first[2] // 2 for p in found)  # none over s01

"""``import --coco`` of hostile annotations: every polygon and RLE checked before pycocotools."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from factories.hostile import Cases, Scene, check_refused

cases = Cases()
case, project_edit = cases.case, cases.project_edit


# -- round 3: import --coco, every polygon and RLE checked before pycocotools sees it
def coco_import(scene: Scene, segmentation=None, *, image: dict | None = None, raw=None) -> list:
    """``import --coco`` of one annotation on the sample project's first photo."""
    from herdstudio.core.project.disk.imageio import image_info

    photo = scene.project / scene.document()["views"][0]["image"]
    info = image_info(photo)
    entry = {"id": 1, "file_name": photo.name, "width": info.width, "height": info.height}
    entry.update(image or {})
    annotation = {"id": 7, "image_id": 1, "category_id": 1, "segmentation": segmentation}
    document = {"images": [entry], "annotations": [annotation], "categories": []}
    text = raw if raw is not None else json.dumps(document)
    return ["import", scene.project, "--coco", scene.file("in.json", text)]


def _photo_hw(scene: Scene) -> tuple[int, int]:
    from herdstudio.core.project.disk.imageio import image_info

    info = image_info(scene.project / scene.document()["views"][0]["image"])
    return info.height, info.width


SQUARE = [2, 2, 20, 2, 20, 20, 2, 20]
COCO_CASES = {
    "coco polygon with NaN": ([[float("nan"), *SQUARE[1:]]], r"NaN is not allowed"),
    "coco polygon with Infinity": ([[float("inf"), *SQUARE[1:]]], r"Infinity is not allowed"),
    "coco polygon at 1e308": ([[1e308, *SQUARE[1:]]], r"polygon 0 lies far outside"),
    "coco polygon at -1e308": ([[-1e308, *SQUARE[1:]]], r"polygon 0 lies far outside"),
    "coco polygon at 1e12": ([[*SQUARE[:3], 1e12, *SQUARE[4:]]], r"lies far outside"),
    "coco empty polygon list": ([], r"has no polygon"),
    "coco empty polygon": ([[]], r"polygon 0 has 0 numbers"),
    "coco nested pairs": ([[[2, 2], [20, 2], [20, 20]]], r"not a flat list of numbers"),
    "coco polygon of 3 numbers": ([[2, 2, 20]], r"has 3 numbers"),
    "coco polygon of 4 numbers (a box?)": ([[2, 2, 20, 20]], r"has 4 numbers"),
    "coco booleans as coordinates": ([[True, 2, 20, 2, 20, 20]], r"not a flat list of numbers"),
    "coco polygon of strings": ([["2", 2, 20, 2, 20, 20]], r"not a flat list of numbers"),
    "coco 3000 polygons": ([SQUARE] * 3000, r"3000 polygons, at most 1000"),
    "coco RLE without size": ({"counts": [0, 10]}, r"needs a size \[height, width\]"),
    "coco RLE 100000x100000": (
        {"size": [100000, 100000], "counts": [0, 10]},
        r"the RLE is 100000x100000 but the photo is",
    ),
    "coco RLE size -1": ({"size": [-1, 10], "counts": [0, 10]}, r"the RLE is 10x-1"),
    "coco RLE 3-entry size": ({"size": [1, 2, 3], "counts": [0, 10]}, r"needs a size"),
    "coco RLE boolean size": ({"size": [True, 10], "counts": [0, 10]}, r"needs a size"),
    "coco RLE 10x10": ({"size": [10, 10], "counts": [0, 100]}, r"the RLE is 10x10 but"),
    "coco segmentation a number": (5, r"the segmentation is int, not polygons or an RLE"),
    "coco segmentation missing": (None, r"the segmentation is nothing"),
}
for name, (segmentation, match) in COCO_CASES.items():
    case(name, match)(lambda scene, s=segmentation: coco_import(scene, s))


def _rle(scene: Scene, counts) -> dict:
    return {"size": list(_photo_hw(scene)), "counts": counts}


RLE_CASES = {
    "coco RLE counts 2**40": (lambda hw: [0, 2**40], r"counts sum to 1099511627776"),
    "coco RLE negative counts": (lambda hw: [hw + 5, -5], r"negative or too many"),
    "coco RLE counts short of h x w": (lambda hw: [0, 10], r"counts sum to 10, not"),
    "coco RLE float counts": (lambda hw: [0.5, hw - 0.5], r"must be whole numbers"),
    "coco RLE boolean counts": (lambda hw: [True, hw - 1], r"must be whole numbers"),
    "coco RLE garbage string": (lambda hw: "not an RLE at all!", r"not COCO's compressed RLE"),
    "coco RLE truncated string": (lambda hw: "0o", r"truncated"),
    "coco RLE string short of h x w": (lambda hw: "52", r"counts sum to 7, not"),
}
for name, (counts, match) in RLE_CASES.items():
    case(name, match)(
        lambda scene, c=counts: coco_import(scene, _rle(scene, c(int(np.prod(_photo_hw(scene))))))
    )


@case("coco instances covering 60 photos", r"cover over 50 times the photo's area")
def _(scene):
    h, w = _photo_hw(scene)
    argv = coco_import(scene, {"size": [h, w], "counts": [0, h * w]})
    document = json.loads(Path(argv[-1]).read_text())
    annotation = document["annotations"][0]
    document["annotations"] = [{**annotation, "id": i} for i in range(60)]
    Path(argv[-1]).write_text(json.dumps(document))
    return argv


@case("coco width given as a string", r"has width '\d+', not a whole number of pixels")
def _(scene):
    return coco_import(scene, [SQUARE], image={"width": str(_photo_hw(scene)[1])})


@case("coco file /dev/zero", r"/dev/zero: is a device or socket")
def _(scene):
    return ["import", scene.project, "--coco", "/dev/zero"]


@case("coco sparse 1 GB file", r"the COCO file is 1\.0 GB, over the 64\.0 MB limit")
def _(scene):
    path = scene.tmp / "sparse.json"
    with open(path, "wb") as handle:
        handle.truncate(1 << 30)
    return ["import", scene.project, "--coco", path]


@case("coco file nested 100000 deep", r"nested 100000 deep")
def _(scene):
    return coco_import(scene, raw="[" * 100000 + "]" * 100000)


@pytest.mark.parametrize("name", list(cases))
def test_hostile_input(scene, capsys, name):
    check_refused(scene, capsys, *cases[name])


def test_no_case_went_missing():
    assert len(cases) >= 34

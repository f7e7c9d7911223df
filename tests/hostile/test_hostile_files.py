"""Hostile project and input files at the CLI: sizes, nesting, names, broken results.

Every damage of tests/core/test_project_damage.py too. Each must exit 2 with one line on
stderr and leave every file as it was.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
from factories.hostile import (
    Cases,
    assert_one_line_error,
    check_refused,
    run_main,
    setter,
    snapshot,
    weird_template,
)

sys.path.append(str(Path(__file__).parents[1] / "core"))  # DAMAGES
from test_project_damage import DAMAGES  # noqa: E402

cases = Cases()
case, project_edit = cases.case, cases.project_edit


# -- sizes and nesting
@case("sparse 4 GB project.json", r"project file is 4\.0 GB, over the 256\.0 MB limit")
def _(scene):
    with open(scene.project / "project.json", "r+b") as handle:
        handle.truncate(4 << 30)
    return ["info", scene.project]


@case("npy header claims 300000x300000 in a project", r"claims 670\.6 GB, over the 2\.0 GB")
def _(scene):
    matrix = scene.project / scene.document()["results"]["distances"]["side"]["matrix"]
    _forge_npy_header(matrix, (300000, 300000))
    return ["info", scene.project]


@case("npy header claims 300000x300000 for order", r"claims 670\.6 GB, over the 2\.0 GB")
def _(scene):
    path = scene.npy("D.npy", np.zeros((3, 3)))
    _forge_npy_header(path, (300000, 300000))
    return ["order", "--distances", path]


@case("npy header larger than the file", r"truncated")
def _(scene):
    path = scene.npy("D.npy", np.zeros((3, 3)))
    _forge_npy_header(path, (300, 300))
    return ["order", "--distances", path]


def _forge_npy_header(path: Path, shape: tuple[int, int]) -> None:
    header = {"descr": "<f8", "fortran_order": False, "shape": shape}
    body = path.read_bytes()[128:]
    text = repr(header).encode().ljust(128 - 10 - 1) + b"\n"
    path.write_bytes(b"\x93NUMPY\x01\x00" + len(text).to_bytes(2, "little") + text + body)


@case("template /dev/zero", r"/dev/zero: is a device or socket")
def _(scene):
    return ["fit", scene.masks / "m0.png", "--template", "/dev/zero"]


@case("template is a folder", r"is a folder")
def _(scene):
    return ["fit", scene.masks / "m0.png", "--template", f"{scene.masks}/"]


NESTED = "[" * 100000 + "]" * 100000


@case("project.json nested 100000 deep", r"nested 100000 deep")
def _(scene):
    (scene.project / "project.json").write_text(NESTED)
    return ["info", scene.project]


@case("template nested 100000 deep", r"nested 100000 deep")
def _(scene):
    return ["fit", scene.masks / "m0.png", "--template", scene.file("t.json", NESTED)]


@case("project template nested 100000 deep", r"views\[0\]\.template: .*nested 100000 deep")
def _(scene):
    (scene.project / "templates").mkdir(exist_ok=True)
    (scene.project / "templates" / "deep.json").write_text(NESTED)
    scene.edit(setter("views", 0, "template", "templates/deep.json"))
    return ["info", scene.project]


@case("project template of 5000 joints", r"has 5000 joints")
def _(scene):
    joints = [{"name": f"j{i}", "parent": f"j{i - 1}" if i else None} for i in range(5000)]
    (scene.project / "templates").mkdir(exist_ok=True)
    (scene.project / "templates" / "chain.json").write_text(json.dumps({"joints": joints}))
    scene.edit(setter("views", 0, "template", "templates/chain.json"))
    return ["info", scene.project]


@case("fit a template of 5000 joints", r"has 5000 joints")
def _(scene):
    joints = [{"name": f"j{i}", "parent": f"j{i - 1}" if i else None} for i in range(5000)]
    template = scene.file("chain.json", json.dumps({"name": "chain", "joints": joints}))
    return ["fit", scene.masks / "m0.png", "--template", template]


@case("number with 5000 digits in project.json", r"not valid JSON \(a number has more than")
def _(scene):
    text = (scene.project / "project.json").read_text()
    (scene.project / "project.json").write_text(text.replace('"seed": 0', '"seed": ' + "9" * 5000))
    return ["info", scene.project]


@case("number with 5000 digits in a template", r"not valid JSON")
def _(scene):
    return ["fit", scene.masks / "m0.png", "--template", scene.file("t.json", "9" * 5000)]


# -- names
project_edit(
    "lone surrogate in a snapshot name",
    r"snapshots\[0\]\.name: .*not valid Unicode",
    setter("snapshots", 0, "name", "\ud800"),
)
project_edit(
    "lone surrogate in a result's inputs",
    r"results\.cycles\.side\.inputs: .*not valid Unicode",
    setter("results", "cycles", "side", "inputs", "a\udfffb"),
)
project_edit(
    "control characters in a mask path are escaped",
    r"'masks/x\\nherdstudio info: error: forged\.png' does not exist",
    setter("snapshots", 0, "mask", "masks/x\nherdstudio info: error: forged.png"),
)


@case("newline in a photo name is escaped", r"x\\nherdstudio new: error: forged\.png")
def _(scene):
    return ["new", scene.tmp / "x\nherdstudio new: error: forged.png", "--out", scene.tmp / "n"]


@case("project.json links outside the folder", r"link to a file outside the project")
def _(scene):
    outside = scene.tmp / "elsewhere.json"
    shutil.move(scene.project / "project.json", outside)
    (scene.project / "project.json").symlink_to(outside)
    return ["info", scene.project]


# -- fits, parameters and results
for key in ("tx", "ty", "scale"):
    project_edit(
        f"placement without {key}",
        rf"results\.fits\.s01\.placement\.{key}: is missing",
        lambda d, key=key: d["results"]["fits"]["s01"]["placement"].pop(key),
    )
for key, value in (("tx", "inf"), ("ty", "-inf"), ("scale", "nan"), ("scale", -1.0)):
    project_edit(
        f"placement {key} {value}",
        rf"results\.fits\.s01\.placement\.{key}: ",
        setter("results", "fits", "s01", "placement", key, value),
    )
project_edit(
    "placement with an unknown key",
    r"placement: unknown key\(s\) rotation",
    setter("results", "fits", "s01", "placement", "rotation", 3),
)
project_edit(
    "fit iou nan",
    r"results\.fits\.s01\.iou: must be a finite number",
    setter("results", "fits", "s01", "iou", "nan"),
)
project_edit(
    "quaternion of 1e308",
    r"pose\.root: .*not a valid rotation",
    setter("results", "fits", "s01", "pose", "root", [1e308, 1e308, 0, 0]),
)
project_edit(
    "tiny quaternion",
    r"pose\.neck: .*not a valid rotation",
    setter("results", "fits", "s01", "pose", "neck", [1e-12, 0, 0, 0]),
)
for name in ("shape_method", "shape_cost", "optimizer", "fit_method"):
    project_edit(
        f"bogus parameters.{name}",
        rf"parameters\.{name}: unknown value 'bogus'",
        setter("parameters", name, "bogus"),
    )
project_edit(
    "parameters.points below the minimum",
    r"parameters\.points: 3 is out of range",
    setter("parameters", "points", 3),
)
project_edit(
    "parameters.fps 1e308",
    r"parameters\.fps: .* out of range",
    setter("parameters", "fps", 1e308),
)
project_edit(
    "cycle order with duplicate ids",
    r"results\.cycles\.side\.order\[1\]: duplicate id",
    setter("results", "cycles", "side", "order", ["s01", "s01", "s02"]),
)


@case("project matrix with negative distances", r"holds negative distances")
def _(scene):
    path = scene.project / scene.document()["results"]["distances"]["side"]["matrix"]
    np.save(path, -np.ones((4, 4)))
    return ["info", scene.project]


@case("project matrix not symmetric", r"is not symmetric")
def _(scene):
    path = scene.project / scene.document()["results"]["distances"]["side"]["matrix"]
    np.save(path, np.arange(16.0).reshape(4, 4))
    return ["info", scene.project]


# -- round 3: every stored value checked on load, every output escaped for its format
for name, value, match in (
    ("link shift 99", 99, r"results\.link\.shift: 99 is out of range \[0, 3\]"),
    ("link shift -100", -100, r"results\.link\.shift: -100 is out of range"),
):
    project_edit(name, match, setter("results", "link", "shift", value))
project_edit(
    "link with empty costs",
    r"results\.link\.costs: is empty",
    setter("results", "link", "costs", []),
)
project_edit(
    "link with no pairs", r"results\.link\.pairs: is empty", setter("results", "link", "pairs", [])
)
project_edit(
    "link pair index 99",
    r"results\.link\.pairs\[0\]: 99 is out of range",
    setter("results", "link", "pairs", [[99, 1], [1, 0], [2, 3], [3, 2]]),
)
project_edit(
    "link confidence nan",
    r"results\.link\.confidence: must be a finite",
    setter("results", "link", "confidence", "nan"),
)
project_edit(
    "link confidence 7",
    r"results\.link\.confidence: 7\.0 is out of range",
    setter("results", "link", "confidence", 7),
)
project_edit(
    "heading confidence nan",
    r"results\.headings\.side\.confidence\.s01: must be a finite",
    setter(
        "results",
        "headings",
        {
            "side": {
                "facing": "left",
                "snapshots": {"s01": "left"},
                "confidence": {"s01": "nan"},
                "digests": {"s01": "x"},
                "inputs": "h",
            }
        },
    ),
)


project_edit(
    "points 5000 (more than the distance code runs)",
    r"parameters\.points: 5000 is out of range \[4, 2000\]",
    setter("parameters", "points", 5000),
)


@case("fit a template whose joint name holds a newline", r"joint name .*holds a control char")
def _(scene):
    template = weird_template(scene, "neck\nMOTION")
    return ["fit", scene.masks / "m0.png", "--template", template]


@case("project template whose joint name holds a newline", r"views\[0\]\.template: .*control")
def _(scene):
    template = weird_template(scene, "neck\nMOTION")
    (scene.project / "templates").mkdir(exist_ok=True)
    shutil.copy(template, scene.project / "templates" / "weird.json")
    scene.edit(lambda d: d["views"][0].update(template="templates/weird.json"))
    return ["info", scene.project]


@pytest.mark.parametrize("name", list(cases))
def test_hostile_input(scene, capsys, name):
    check_refused(scene, capsys, *cases[name])


@pytest.mark.parametrize("name", list(DAMAGES))
def test_damaged_project(scene, capsys, name):
    damage, _, message = DAMAGES[name]
    damage(scene.project)
    before = snapshot(scene)
    code = run_main(["info", scene.project])
    _, err = capsys.readouterr()
    assert_one_line_error(code, err, message)
    assert snapshot(scene) == before


def test_no_case_went_missing():
    assert len(cases) >= 49
    assert len(DAMAGES) >= 52

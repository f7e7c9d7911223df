"""Hostile arguments and output paths at the CLI: out of range, wrong type, refused outputs."""

from __future__ import annotations

import json

import numpy as np
import pytest
from factories.hostile import Cases, check_refused

cases = Cases()
case, project_edit = cases.case, cases.project_edit


# -- arguments
CUT = ("cut", "{photo}", "--out", "{tmp}/m.png")
ARGUMENTS = {
    "cut --rect 1e308": (CUT + ("--rect", "1e308,0,10,10"), r"--rect .*within ±1000000"),
    "cut --rect nan": (CUT + ("--rect", "nan,0,10,10"), r"--rect 'nan,0,10,10': use X,Y,W,H"),
    "cut --rect empty": (CUT + ("--rect", ""), r"--rect '': use X,Y,W,H"),
    "cut --fg 1e308": (CUT + ("--rect", "1,1,20,20", "--fg", "1,1,1e308"), r"--fg .*within"),
    "cut --iterations 1000": (CUT + ("--rect", "1,1,20,20", "--iterations", "1000"), "at most"),
    "cut --max-side 0": (CUT + ("--rect", "1,1,20,20", "--max-side", "0"), r"from 16 to"),
    "cut --max-side x": (CUT + ("--rect", "1,1,20,20", "--max-side", "x"), "not a whole number"),
    "export --fps 1e-9": (("export", "{anim}", "{tmp}/o", "--fps", "1e-9"), r"--fps: must be"),
    "export --fps 1e9": (("export", "{anim}", "{tmp}/o", "--fps", "1e9"), r"--fps: must be"),
    "export --fps nan": (("export", "{anim}", "{tmp}/o", "--fps", "nan"), r"--fps: must be"),
    "export --speed 1e-300": (("export", "{anim}", "{tmp}/o", "--speed", "1e-300"), "--speed"),
    "export --speed -1": (("export", "{anim}", "{tmp}/o", "--speed", "-1"), "--speed"),
    "export --inbetweens 0": (("export", "{anim}", "{tmp}/o", "--inbetweens", "0"), "from 1 to"),
    "export --inbetweens 99": (("export", "{anim}", "{tmp}/o", "--inbetweens", "99"), "to 8"),
    "export --formats bogus": (("export", "{anim}", "{tmp}/o", "--formats", "gif,psd"), "psd"),
    "export --mode bogus": (("export", "{anim}", "{tmp}/o", "--mode", "sideways"), "invalid"),
    "fit --budget 0": (("fit", "{masks}/m0.png", "--template", "horse", "--budget", "0"), "10 to"),
    "fit --budget -5": (("fit", "{masks}/m0.png", "--template", "horse", "--budget", "-5"), "to"),
    "fit --seed -1": (("fit", "{masks}/m0.png", "--template", "horse", "--seed", "-1"), "0 to"),
    "fit --view 0,0,0": (("fit", "{masks}/m0.png", "--template", "horse", "--view", "0,0,0"), "0"),
    "fit --view bogus": (
        ("fit", "{masks}/m0.png", "--template", "horse", "--view", "up"),
        "--view",
    ),
    "fit template unicorn": (("fit", "{masks}/m0.png", "--template", "unicorn"), "unicorn"),
    "order --seed abc": (("order", "{masks}", "--seed", "abc"), "not a whole number"),
    "order --seed 2**64": (("order", "{masks}", "--seed", str(2**64)), "must be from 0"),
    "order --points 3": (("order", "{masks}", "--points", "3"), "from 4 to 2000"),
    "distances --points 100000": (
        ("distances", "{masks}", "--out", "{tmp}/D.npy", "--points", "100000"),
        "from 4 to 2000",
    ),
    "order --method garbage": (("order", "{masks}", "--method", "garbage"), "invalid choice"),
    "unknown command": (("frobnicate",), "invalid choice"),
    "unknown option": (("info", "{project}", "--colour"), "unrecognized arguments"),
    "missing argument": (("export", "{anim}"), "required"),
}
for name, (argv, match) in ARGUMENTS.items():

    def setup(scene, argv=argv):
        where = {
            "photo": scene.photo,
            "tmp": scene.tmp,
            "anim": scene.anim,
            "masks": scene.masks,
            "project": scene.project,
        }
        return [a.format(**where) for a in argv]

    case(name, match)(setup)


MATRICES = {
    "order --distances 0x0": (np.zeros((0, 0)), "at least 3 snapshots"),
    "order --distances 2x2": (np.zeros((2, 2)), "at least 3 snapshots"),
    "order --distances 1-D": (np.zeros(5), "must be square"),
    "order --distances 3x4": (np.zeros((3, 4)), "must be square"),
    "order --distances with inf": (np.array([[0, 1, np.inf], [1, 0, 1], [np.inf, 1, 0]]), "inf"),
    "order --distances with nan": (np.array([[0, 1, np.nan], [1, 0, 1], [np.nan, 1, 0]]), "NaN"),
    "order --distances negative": (-np.ones((3, 3)), "negative"),
    "order --distances asymmetric": (np.arange(9.0).reshape(3, 3), "not symmetric"),
    "order --distances of text": (np.array([["a"] * 3] * 3), "not real numbers"),
    "order --distances pickled": (np.array([{"a": 1}] * 9, dtype=object), "Python objects"),
}
for name, (matrix, match) in MATRICES.items():
    case(name, match)(
        lambda scene, matrix=matrix: ["order", "--distances", scene.npy("D.npy", matrix)]
    )


@case("order --distances not numpy", r"not a \.npy array file")
def _(scene):
    return ["order", "--distances", scene.file("D.npy", b"\x93NUMPY garbage")]


# -- output paths
@case("distances --out names a folder", r"--out .*: is a folder")
def _(scene):
    return ["distances", scene.masks, "--out", scene.masks]


@case("distances --out in a missing folder", r"does not exist")
def _(scene):
    return ["distances", scene.masks, "--out", scene.tmp / "nope" / "D.npy"]


@case("distances --out under /proc", r"/proc/herdstudio-test\.npy: ")
def _(scene):
    return ["distances", scene.masks, "--out", "/proc/herdstudio-test.npy"]


@case("fit --overlay names a folder", r"--overlay .*: is a folder")
def _(scene):
    return ["fit", scene.masks / "m0.png", "--template", "horse", "--overlay", scene.tmp]


@case("fit --overlay in a missing folder", r"does not exist")
def _(scene):
    return [
        "fit",
        scene.masks / "m0.png",
        "--template",
        "horse",
        "--overlay",
        scene.tmp / "x/o.png",
    ]


@case("cut --out names a folder", r"cannot write")
def _(scene):
    return ["cut", scene.photo, "--rect", "1,1,40,40", "--out", scene.tmp]


@case("export OUT is a file", r"is a file, not a folder")
def _(scene):
    return ["export", scene.anim, scene.file("o.txt", "x")]


@case("export OUT is the project folder", r"inside the project folder")
def _(scene):
    return ["export", scene.anim, scene.anim]


@case("export OUT is PROJECT/masks", r"inside the project folder")
def _(scene):
    return ["export", scene.anim, scene.anim / "masks"]


@case("export over a user's player.html", r"player\.html .*not written by herdstudio")
def _(scene):
    scene.file("o/player.html", "<p>my page</p>")
    return ["export", scene.anim, scene.tmp / "o"]


@case("export over a user's frame", r"side_00\.png .*not written by herdstudio")
def _(scene):
    scene.file("o/frames/side_00.png", b"my drawing")
    return ["export", scene.anim, scene.tmp / "o"]


@case("export through a linked frames folder", r"frames is a link")
def _(scene):
    (scene.tmp / "o").mkdir()
    (scene.tmp / "elsewhere").mkdir()
    (scene.tmp / "o" / "frames").symlink_to(scene.tmp / "elsewhere")
    return ["export", scene.anim, scene.tmp / "o"]


@case("new over a non-empty folder", r"already exists and is not empty")
def _(scene):
    return ["new", scene.photo, "--out", scene.project]


@case("info on a file", r"no such project folder")
def _(scene):
    return ["info", scene.photo]


@case("export of a project without cycles", r"no ordered cycle")
def _(scene):
    document = json.loads((scene.anim / "project.json").read_text())
    document["results"].update(cycles={}, link=None)
    (scene.anim / "project.json").write_text(json.dumps(document))
    return ["export", scene.anim, scene.tmp / "o"]


@case("export --scale 64 that would not fit in memory", r"frames would be \d+x\d+ px.*need")
def _(scene):
    argv = ["export", scene.anim, scene.tmp / "o", "--formats", "sheet", "--scale", "64"]
    return [*argv, "--padding", "4096"]  # the scene's sprites are small; a herd's are not


@case("export --min-height 16384 that would not fit", r"frames would be \d+x\d+ px; 4 of them need")
def _(scene):
    return ["export", scene.anim, scene.tmp / "o", "--formats", "sheet", "--min-height", "16384"]


@pytest.mark.parametrize("name", list(cases))
def test_hostile_input(scene, capsys, name):
    check_refused(scene, capsys, *cases[name])


def test_no_case_went_missing():
    assert len(cases) >= 58

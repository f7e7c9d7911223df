"""Hostile input at the CLI: exit 2, one line on stderr, no traceback, no hang, nothing changed.

The cases of issue 14 (sizes without bounds, deep JSON, huge numbers, bad names, broken
fits, bogus parameters, out-of-range arguments, bad output paths, FIFOs, links, a full
disk) plus every damage of tests/core/test_project_damage.py, each run through
``herdstudio``'s ``main`` (FIFOs and resource limits in a real process with a timeout).
After each, the project folders are byte-identical to before.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

sys.path.append(str(Path(__file__).parent / "core"))  # project_samples, DAMAGES

from factories.export_synth import synthetic_project  # noqa: E402
from factories.project_samples import sample_project, write_photos  # noqa: E402
from test_project_damage import DAMAGES  # noqa: E402

from herdstudio.cli import main  # noqa: E402
from herdstudio.core.export.folder import export_project  # noqa: E402
from herdstudio.core.order import ordering  # noqa: E402
from herdstudio.core.pipeline import stale_results  # noqa: E402
from herdstudio.core.pose import posing  # noqa: E402
from herdstudio.core.project.disk.io import save_project  # noqa: E402
from herdstudio.core.project.model import Project  # noqa: E402

TIMEOUT = 60


@dataclass
class Scene:
    """A scratch folder with a saved sample project, an exportable project, masks, a photo."""

    tmp: Path
    project: Path
    anim: Path
    masks: Path
    photo: Path

    def document(self) -> dict:
        return json.loads((self.project / "project.json").read_text())

    def write_document(self, document: dict) -> None:
        (self.project / "project.json").write_text(json.dumps(document, indent=1))

    def edit(self, change: Callable[[dict], object]) -> None:
        document = self.document()
        change(document)
        self.write_document(document)

    def npy(self, name: str, array: np.ndarray) -> Path:
        path = self.tmp / name
        np.save(path, array, allow_pickle=array.dtype == object)
        return path

    def file(self, name: str, data: bytes | str) -> Path:
        path = self.tmp / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data.encode("utf-8", "surrogatepass") if isinstance(data, str) else data)
        return path


@pytest.fixture(scope="module")
def pristine(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("hostile")
    save_project(sample_project(write_photos(root / "photos")), root / "p.herd")
    anim = synthetic_project(root / "anim-photos", views=(("side", 4, "half"),))
    save_project(fresh(anim), root / "anim.herd")
    masks = root / "masks"
    masks.mkdir()
    for i in range(4):
        mask = np.zeros((40, 60), np.uint8)
        mask[10 : 25 + 2 * i, 10 : 40 + 3 * i] = 255
        Image.fromarray(mask).save(masks / f"m{i}.png")
    return root


@pytest.fixture
def scene(pristine, tmp_path) -> Scene:
    for name in ("p.herd", "anim.herd", "masks", "photos", "anim-photos"):
        shutil.copytree(pristine / name, tmp_path / name, symlinks=True)
    anim = tmp_path / "anim.herd"
    document = json.loads((anim / "project.json").read_text())
    for view in document["views"]:  # the copy's photos, not the pristine ones
        view["image"] = view["image"].replace(str(pristine), str(tmp_path))
    (anim / "project.json").write_text(json.dumps(document))
    return Scene(
        tmp_path,
        tmp_path / "p.herd",
        anim,
        tmp_path / "masks",
        tmp_path / "photos" / "top.png",
    )


def fresh(project: Project) -> Project:
    """The project with every result's inputs current (so export warns about nothing)."""
    for view, cycle in project.cycles.items():
        project.cycles[view] = replace(cycle, inputs=ordering.cycle_inputs(project, view))
    for sid, fit in project.fits.items():
        project.fits[sid] = replace(fit, inputs=posing.fit_inputs(project, sid))
    assert not stale_results(project)
    return project


def run_main(argv: list[str]) -> int:
    try:
        return main([str(a) for a in argv])
    except SystemExit as stop:  # argparse
        return int(stop.code or 0)


def digest(folder: Path) -> dict[str, object]:
    """Every file (content hash; huge sparse ones by size and mtime), link and folder."""
    found: dict[str, object] = {}
    for path in sorted(folder.rglob("*")):
        key = path.relative_to(folder).as_posix()
        if path.is_symlink():
            found[key] = "link:" + os.readlink(path)
        elif path.is_file() and path.stat().st_size > 64 << 20:
            found[key] = (path.stat().st_size, path.stat().st_mtime_ns)
        elif path.is_file():
            found[key] = hashlib.sha1(path.read_bytes()).hexdigest()
        else:
            found[key] = "dir" if path.is_dir() else "special"
    return found


def snapshot(scene: Scene) -> dict:
    """Every file of the scene: the projects, their photos, the masks, the user's files."""
    return digest(scene.tmp)


def assert_one_line_error(code: int, err: str, match: str) -> None:
    assert code == 2, err
    assert "Traceback" not in err, err
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert re.search(match, err), err


# ---------------------------------------------------------------------------- cases

CASES: dict[str, tuple[Callable[[Scene], list], str]] = {}


def case(name: str, match: str):
    """Register ``setup(scene) -> argv``; ``match`` is a regex the error line must hold."""

    def register(setup: Callable[[Scene], list]) -> Callable[[Scene], list]:
        assert name not in CASES
        CASES[name] = (setup, match)
        return setup

    return register


def project_edit(name: str, match: str, change: Callable[[dict], object]) -> None:
    """A case: ``herdstudio info`` on the project with project.json edited by ``change``."""

    def setup(scene: Scene) -> list:
        scene.edit(change)
        return ["info", scene.project]

    case(name, match)(setup)


def setter(*path_and_value):
    *path, value = path_and_value

    def change(document: dict) -> None:
        target = document
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value

    return change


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


# -- round 3 (issue 23): no output over the project, its photos or the command's inputs
def _anim_photo(scene: Scene) -> Path:
    return scene.anim / json.loads((scene.anim / "project.json").read_text())["views"][0]["image"]


def _first_mask(scene: Scene) -> Path:
    return scene.project / scene.document()["snapshots"][0]["mask"]


def _project_cut(scene: Scene, *more) -> list:
    return ["cut", "--project", scene.project, "--rect", "2,2,20,20", *more]


INSIDE = r"refusing to write .*inside the project folder"
OUTPUT_CASES = {
    "export-masks coco over project.json": (
        lambda s: ["export-masks", s.project, s.project / "project.json", "--format", "coco"],
        INSIDE,
    ),
    "export-masks coco over a mask": (
        lambda s: ["export-masks", s.project, _first_mask(s), "--format", "coco"],
        INSIDE,
    ),
    "export-masks coco over the photo": (
        lambda s: ["export-masks", s.anim, _anim_photo(s), "--format", "coco"],
        INSIDE,
    ),
    "export-masks into the project folder": (
        lambda s: ["export-masks", s.project, s.project],
        INSIDE,
    ),
    "run --export into the project, before the pipeline runs": (
        lambda s: ["run", s.anim, "--export", s.anim / "out"],
        INSIDE,
    ),
    "export-masks into PROJECT/masks": (
        lambda s: ["export-masks", s.project, s.project / "masks"],
        INSIDE,
    ),
    "cut --overlay over the project's photo": (
        lambda s: _project_cut(s, "--overlay", s.project / "images" / "top.png"),
        INSIDE,
    ),
    "cut --out over the project's photo": (
        lambda s: _project_cut(s, "--out", s.project / "images" / "top.png"),
        INSIDE,
    ),
    "cut --overlay over a mask": (lambda s: _project_cut(s, "--overlay", _first_mask(s)), INSIDE),
    "cut --overlay over project.json": (
        lambda s: _project_cut(s, "--overlay", s.project / "project.json"),
        INSIDE,
    ),
    "cut --out over its own photo": (
        lambda s: ["cut", s.photo, "--rect", "2,2,20,20", "--out", s.photo],
        r"it is an input of this command",
    ),
    "cut --overlay over its own photo": (
        lambda s: [
            "cut",
            s.photo,
            "--rect",
            "2,2,20,20",
            "--out",
            s.tmp / "m.png",
            "--overlay",
            s.photo,
        ],
        r"--overlay .*top\.png: refusing .*an input of this command",
    ),
    "cut --overlay over the --out mask": (
        lambda s: [
            "cut",
            s.photo,
            "--rect",
            "2,2,20,20",
            "--out",
            s.tmp / "m.png",
            "--overlay",
            s.tmp / "m.png",
        ],
        r"--overlay .*m\.png: refusing",
    ),
    "cut --overlay into a missing folder fails before the cut": (
        lambda s: _project_cut(s, "--overlay", s.tmp / "nope" / "o.png"),
        r"--overlay .*nope/o\.png: the folder .*nope does not exist",
    ),
    "fit --overlay over its own mask": (
        lambda s: [
            "fit",
            s.masks / "m0.png",
            "--template",
            "horse",
            "--overlay",
            s.masks / "m0.png",
        ],
        r"an input of this command",
    ),
    "distances --out over a mask": (
        lambda s: ["distances", s.masks, "--out", s.masks / "m1.png"],
        r"an input of this command",
    ),
}
for name, (setup, match) in OUTPUT_CASES.items():
    case(name, match)(setup)


def _anim_mask_names(scene: Scene) -> list[str]:
    document = json.loads((scene.anim / "project.json").read_text())
    return [f"{s['view']}_{s['id']}.png" for s in document["snapshots"]]


@case("export-masks over a user's own PNG", r"side_\w+\.png .*not written by herdstudio")
def _(scene):
    scene.file(f"o/{_anim_mask_names(scene)[0]}", b"my own drawing")
    return ["export-masks", scene.anim, scene.tmp / "o"]


@case("export-masks coco over a user's JSON", r"o\.json was not written by herdstudio")
def _(scene):
    scene.file("o.json", '{"mine": true}')
    return ["export-masks", scene.anim, scene.tmp / "o.json", "--format", "coco"]


@case("export over a player.html a sha1-less manifest lists", r"player\.html .*not written by")
def _(scene):
    scene.file("o2/player.html", "<p>my edited page</p>")
    scene.file("o2/.herdstudio-export.json", json.dumps({"files": ["player.html"]}))
    return ["export", scene.anim, scene.tmp / "o2", "--formats", "player"]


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


def _weird_template(scene: Scene, joint_name: str) -> Path:
    from herdstudio.core.pose.skeleton import load_template, template_to_json

    data = template_to_json(load_template("horse"))
    old = data["joints"][1]["name"]
    for joint in data["joints"]:
        joint["name"] = joint_name if joint["name"] == old else joint["name"]
        if joint.get("parent") == old:
            joint["parent"] = joint_name
        if joint.get("mirror") == old:
            joint["mirror"] = joint_name
    return scene.file("weird.json", json.dumps(data))


@case("fit a template whose joint name holds a newline", r"joint name .*holds a control char")
def _(scene):
    template = _weird_template(scene, "neck\nMOTION")
    return ["fit", scene.masks / "m0.png", "--template", template]


@case("project template whose joint name holds a newline", r"views\[0\]\.template: .*control")
def _(scene):
    template = _weird_template(scene, "neck\nMOTION")
    (scene.project / "templates").mkdir(exist_ok=True)
    shutil.copy(template, scene.project / "templates" / "weird.json")
    scene.edit(lambda d: d["views"][0].update(template="templates/weird.json"))
    return ["info", scene.project]


@case("export --scale 64 that would not fit in memory", r"frames would be \d+x\d+ px.*need")
def _(scene):
    argv = ["export", scene.anim, scene.tmp / "o", "--formats", "sheet", "--scale", "64"]
    return [*argv, "--padding", "4096"]  # the scene's sprites are small; a herd's are not


@case("export --min-height 16384 that would not fit", r"frames would be \d+x\d+ px; 4 of them need")
def _(scene):
    return ["export", scene.anim, scene.tmp / "o", "--formats", "sheet", "--min-height", "16384"]


# ---------------------------------------------------------------------------- tests


@pytest.mark.parametrize("name", list(CASES))
def test_hostile_input(scene, capsys, name):
    setup, match = CASES[name]
    argv = setup(scene)
    before = snapshot(scene)
    code = run_main(argv)
    out, err = capsys.readouterr()
    if os.environ.get("HERDSTUDIO_SHOW_ERRORS"):
        print(f"{name}: {err.strip()}", file=sys.__stderr__)
    assert_one_line_error(code, err, match)
    assert snapshot(scene) == before
    foreign = scene.tmp / "o"
    if foreign.is_dir():  # a refused export wrote nothing
        assert not [p for p in foreign.rglob("*") if p.name.startswith((".herd", "sprites"))]


@pytest.mark.parametrize("name", list(DAMAGES))
def test_damaged_project(scene, capsys, name):
    damage, _, message = DAMAGES[name]
    damage(scene.project)
    before = snapshot(scene)
    code = run_main(["info", scene.project])
    _, err = capsys.readouterr()
    assert_one_line_error(code, err, message)
    assert snapshot(scene) == before


# -- real processes: FIFOs (must not hang), resource limits


def fifo(scene: Scene, name: str) -> Path:
    path = scene.tmp / name
    os.mkfifo(path)
    return path


def _replace_with_fifo(path: Path) -> Path:
    path.unlink()
    os.mkfifo(path)
    return path


PROCESS_CASES: dict[str, tuple[Callable[[Scene], list], str]] = {
    "cut a FIFO photo": (
        lambda s: ["cut", fifo(s, "p.png"), "--rect", "1,1,9,9", "--out", s.tmp / "m.png"],
        "FIFO",
    ),
    "fit a FIFO mask": (lambda s: ["fit", fifo(s, "m.png"), "--template", "horse"], "FIFO"),
    "fit a FIFO template": (
        lambda s: ["fit", s.masks / "m0.png", "--template", fifo(s, "t.json")],
        "FIFO",
    ),
    "order --distances FIFO": (lambda s: ["order", "--distances", fifo(s, "D.npy")], "FIFO"),
    "order a FIFO mask": (
        lambda s: ["order", *sorted(s.masks.iterdir()), fifo(s, "m.png")],
        "FIFO",
    ),
    "new from a FIFO photo": (lambda s: ["new", fifo(s, "p.jpg"), "--out", s.tmp / "n"], "FIFO"),
    "info with a FIFO project.json": (
        lambda s: ["info", _replace_with_fifo(s.project / "project.json")],
        "no such project folder",
    ),
    "import a FIFO COCO file": (
        lambda s: ["import", s.project, "--coco", fifo(s, "in.json")],
        "FIFO",
    ),
    "info with a FIFO mask": (
        lambda s: [
            "info",
            _replace_with_fifo(s.project / s.document()["snapshots"][0]["mask"]).parent.parent,
        ],
        "is not a regular file",
    ),
}


def run_process(argv: list, env: dict | None = None, **kwargs) -> subprocess.CompletedProcess:
    root = str(Path(__file__).resolve().parent.parent)
    env = {**os.environ, **(env or {}), "PYTHONPATH": root}
    return subprocess.run(
        [sys.executable, "-m", "herdstudio", *map(str, argv)],
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        env=env,
        **kwargs,
    )


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
@pytest.mark.parametrize("name", list(PROCESS_CASES))
def test_fifo_inputs_do_not_hang(scene, name):
    setup, match = PROCESS_CASES[name]
    argv = setup(scene)
    if name == "info with a FIFO project.json":
        argv = ["info", scene.project]
        match = "FIFO"
    done = run_process(argv)  # raises TimeoutExpired on a hang
    assert_one_line_error(done.returncode, done.stderr, match)


@pytest.mark.slow
@pytest.mark.skipif(sys.platform == "win32", reason="POSIX resource limits")
def test_a_file_size_limit_during_save_is_one_line_and_leaves_nothing(scene):
    import resource

    out = scene.tmp / "n.herd"
    big = scene.tmp / "big.png"
    Image.fromarray(np.random.default_rng(0).integers(0, 255, (300, 300, 3), np.uint8)).save(big)

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))

    done = run_process(["new", big, "--out", out], preexec_fn=limit)
    assert_one_line_error(done.returncode, done.stderr, r"cannot save: File too large")
    assert not [p for p in out.rglob("*") if p.is_file() and p.stat().st_size]


@pytest.mark.slow
def test_exports_of_odd_but_valid_input_succeed(scene):
    """A folder name that is not UTF-8, a FIFO where the manifest goes: export works."""
    odd = Path(os.fsdecode(bytes(scene.tmp) + b"/caf\xe9.herd"))
    shutil.copytree(scene.anim, odd)
    out = scene.tmp / "o"
    out.mkdir()
    os.mkfifo(out / ".herdstudio-export.json")
    done = run_process(["export", odd, out, "--formats", "sheet", "player"])
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    assert (out / "player.html").is_file() and (out / ".herdstudio-export.json").is_file()
    strict = {"PYTHONIOENCODING": "utf-8:strict"}  # a UTF-8 desktop locale's stdout
    done = run_process(["info", odd], env=strict)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    assert "caf\\udce9.herd: 1 view(s)" in done.stdout


def test_the_suite_is_big_enough():
    assert len(CASES) + len(PROCESS_CASES) >= 60
    assert len(DAMAGES) >= 52


def test_export_reference_project_is_exportable(scene):
    """The scene's exportable project really exports (so refusals above are about OUT)."""
    from herdstudio.core.project.disk.io import load_project

    export_project(load_project(scene.anim), scene.tmp / "ok")
    assert (scene.tmp / "ok" / "sprites.png").is_file()


def test_formats_comma_or_space_separated_as_the_help_says(scene, capsys):
    out = scene.tmp / "o"
    assert run_main(["export", scene.anim, out, "--formats", "gif,sheet", "player"]) == 0
    assert {p.name for p in out.iterdir()} >= {"preview.gif", "sprites.png", "player.html"}
    assert not (out / "preview.apng").exists()


@pytest.mark.slow
def test_a_save_while_the_folder_is_locked_waits_then_names_the_holder(scene):
    from herdstudio.core.project.disk.lock import folder_lock

    out = scene.tmp / "n.herd"
    out.mkdir()
    with folder_lock(out):  # another saver holds the folder
        done = run_process(["new", scene.photo, "--out", out])
    pattern = rf"project is being written by process {os.getpid()} on .*waited 5 s"
    assert_one_line_error(done.returncode, done.stderr, pattern)
    assert [p.name for p in out.iterdir()] == [".herdstudio.lock"]


def test_info_warns_about_a_truncated_photo(scene, capsys):
    photo = scene.project / "images" / "side_photo.jpg"
    photo.write_bytes(photo.read_bytes()[: photo.stat().st_size // 2])
    assert run_main(["info", scene.project]) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "warning: view side: " in err and "truncated" in err, err


# -- round 3 (issue 23): outputs that must succeed without touching the user's files


def test_a_manifest_entry_without_sha1_is_never_deleted(scene, capsys):
    out = scene.tmp / "o"
    scene.file("o/notes.txt", "my notes")
    scene.file("o/.herdstudio-export.json", json.dumps({"files": ["notes.txt"]}))
    assert run_main(["export", scene.anim, out, "--formats", "player"]) == 0
    assert (out / "notes.txt").read_text() == "my notes"
    assert "removed old notes.txt" not in capsys.readouterr().out


def test_export_masks_replaces_its_own_files_and_keeps_an_export_beside_it(scene, capsys):
    out = scene.tmp / "o"
    assert run_main(["export", scene.anim, out, "--formats", "player"]) == 0
    assert run_main(["export-masks", scene.anim, out]) == 0
    assert run_main(["export-masks", scene.anim, out]) == 0  # its own files: replaced
    assert run_main(["export", scene.anim, out, "--formats", "player"]) == 0
    names = {p.name for p in out.iterdir()}
    assert "player.html" in names and set(_anim_mask_names(scene)) <= names
    assert run_main(["export-masks", scene.anim, out / "m.json", "--format", "coco"]) == 0
    assert run_main(["export-masks", scene.anim, out / "m.json", "--format", "coco"]) == 0


def test_temporary_files_of_a_killed_run_are_swept(scene, capsys):
    left = [scene.project / "masks" / ".herdtmp-abc.part", scene.project / ".herdtmp-x.part"]
    for path in left:
        path.write_bytes(b"half a mask")
    out = scene.tmp / "o"
    scene.file("o/.herdtmp-def.part", b"half a png")
    from herdstudio.core.project.disk.io import load_project

    save_project(load_project(scene.project))
    assert not [p for p in left if p.exists()]
    assert run_main(["export-masks", scene.anim, out]) == 0
    assert not (out / ".herdtmp-def.part").exists()


def test_save_as_refuses_a_folder_with_files_or_inside_the_project(scene):
    from herdstudio.core.errors import ExportError
    from herdstudio.core.project.disk.io import load_project
    from herdstudio.core.project.outputs import check_save_folder

    project = load_project(scene.project)
    check_save_folder(scene.project, project)  # its own folder
    check_save_folder(scene.tmp / "new.herd", project)
    with pytest.raises(ExportError, match="not empty"):
        check_save_folder(scene.photo.parent, project)  # the photos' folder
    with pytest.raises(ExportError, match="inside the project folder"):
        check_save_folder(scene.project / "masks", project)


@pytest.mark.parametrize("joint", ["neck bone", "neck{", "End Site", "End", "häls", "MOTION"])
def test_bvh_joint_names_are_one_safe_token_each(scene, joint):
    from herdstudio.core.export.bvh import bvh_text
    from herdstudio.core.pose.skeleton import load_template

    template = load_template(_weird_template(scene, joint))
    frames = 2
    rotations = np.tile([1.0, 0, 0, 0], (frames, len(template.names), 1))
    text = bvh_text(template, rotations, np.zeros((frames, 3)), fps=24.0)
    text.encode("ascii")  # no UnicodeEncodeError
    lines = [line.split() for line in text.splitlines()]
    declared = [words[1] for words in lines if words and words[0] in ("ROOT", "JOINT")]
    assert all(len(words) == 2 for words in lines if words and words[0] in ("ROOT", "JOINT"))
    assert len(set(declared)) == len(template.names) and "{" not in "".join(declared)
    assert sum(words == ["MOTION"] for words in lines) == 1
    assert not {"End", "Site", "MOTION"} & set(declared)


def test_info_escapes_a_template_name_with_a_newline(scene, capsys):
    scene.edit(lambda d: d["views"][0].update(template="horse\nforged: line"))
    run_main(["info", scene.project])
    out = capsys.readouterr().out
    assert not any(line.startswith("forged") for line in out.splitlines()), out


def test_json_output_holds_no_bare_nan():
    from herdstudio.core.project.disk.atomic import finite_json

    text = finite_json({"cost": float("nan"), "costs": [float("inf"), 1.0]}, indent=2)
    assert json.loads(text) == {"cost": "nan", "costs": ["inf", 1.0]}


def test_view_flags_read_the_herd_median_once_and_agree_with_one_by_one():
    """``FlagMemo.flags`` (sorted once, O(N log N)) gives each snapshot's own flags."""
    from herdstudio.core.cut.accept import FlagMemo, snapshot_flags
    from herdstudio.core.project.model import Snapshot

    rng = np.random.default_rng(3)
    herd = []
    for i in range(40):
        h, w = rng.integers(3, 12, 2)
        mask = rng.random((h, w)) < rng.choice([0.05, 0.6, 0.9])
        mask[0, 0] = True
        herd.append(Snapshot(f"s{i:02d}", "side", mask, (20 + i, 20, int(w), int(h))))
    herd.append(herd[0].__class__("dup", "side", herd[1].mask, herd[1].bbox))  # a tie
    together = FlagMemo().flags(herd, (200, 200))
    assert together == {s.id: snapshot_flags(s, (200, 200), herd) for s in herd}
    assert any("small" in f for f in together.values())


def test_a_template_is_never_saved_over_the_project_or_its_photos(scene):
    from herdstudio.core.errors import ExportError
    from herdstudio.core.project.disk.io import load_project
    from herdstudio.core.project.outputs import check_template_output

    project = load_project(scene.project)
    check_template_output(scene.project / "templates" / "mine.json", project)
    check_template_output(scene.tmp / "mine.json", project)
    for path, why in (
        (scene.project / "project.json", "the project file"),
        (scene.project / "images" / "top.png", "the photo of view"),
        (_first_mask(scene), "inside the project's masks folder"),
    ):
        with pytest.raises(ExportError, match=why):
            check_template_output(path, project)

"""The hostile CLI suite's scene and helpers (tests/hostile/).

Each case is ``setup(scene) -> argv`` plus a regex the one error line must hold; it is run
through ``herdstudio``'s ``main`` and must exit 2 with one line on stderr, no traceback,
and every file of the scene byte-identical to before (``check_refused``).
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
from PIL import Image

from factories.export_synth import synthetic_project
from factories.project_samples import sample_project, write_photos
from herdstudio.cli import main
from herdstudio.core.order import ordering
from herdstudio.core.pipeline import stale_results
from herdstudio.core.pose import posing
from herdstudio.core.pose.template_json import load_template, template_to_json
from herdstudio.core.project.disk.io import save_project
from herdstudio.core.project.model import Project

TIMEOUT = 60
"""Seconds a real process may run before it counts as a hang."""

Setup = Callable[["Scene"], list]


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


def build_pristine(root: Path) -> Path:
    """The scene's files, made once: a sample project, an exportable one, four masks."""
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


def make_scene(pristine: Path, tmp_path: Path) -> Scene:
    """A private copy of the pristine files in ``tmp_path`` (the anim project's photos too)."""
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


class Cases(dict[str, tuple[Setup, str]]):
    """Named hostile cases of one test module: ``name -> (setup, match)``."""

    def case(self, name: str, match: str) -> Callable[[Setup], Setup]:
        """Register ``setup(scene) -> argv``; ``match`` is a regex the error line must hold."""

        def register(setup: Setup) -> Setup:
            assert name not in self, name
            self[name] = (setup, match)
            return setup

        return register

    def project_edit(self, name: str, match: str, change: Callable[[dict], object]) -> None:
        """A case: ``herdstudio info`` on the project with project.json edited by ``change``."""

        def setup(scene: Scene) -> list:
            scene.edit(change)
            return ["info", scene.project]

        self.case(name, match)(setup)


def setter(*path_and_value):
    *path, value = path_and_value

    def change(document: dict) -> None:
        target = document
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value

    return change


def check_refused(scene: Scene, capsys, setup: Setup, match: str) -> None:
    """Run a case: exit 2, one line matching ``match``, every file of the scene unchanged."""
    argv = setup(scene)
    before = snapshot(scene)
    code = run_main(argv)
    out, err = capsys.readouterr()
    if os.environ.get("HERDSTUDIO_SHOW_ERRORS"):
        print(f"{argv}: {err.strip()}", file=sys.__stderr__)
    assert_one_line_error(code, err, match)
    assert snapshot(scene) == before
    foreign = scene.tmp / "o"
    if foreign.is_dir():  # a refused export wrote nothing
        assert not [p for p in foreign.rglob("*") if p.name.startswith((".herd", "sprites"))]


def weird_template(scene: Scene, joint_name: str) -> Path:
    """A horse template file whose second joint is called ``joint_name``."""
    data = template_to_json(load_template("horse"))
    old = data["joints"][1]["name"]
    for joint in data["joints"]:
        joint["name"] = joint_name if joint["name"] == old else joint["name"]
        if joint.get("parent") == old:
            joint["parent"] = joint_name
        if joint.get("mirror") == old:
            joint["mirror"] = joint_name
    return scene.file("weird.json", json.dumps(data))


def fifo(scene: Scene, name: str) -> Path:
    """A new FIFO in the scene (reading it blocks until someone writes)."""
    path = scene.tmp / name
    os.mkfifo(path)
    return path


def replace_with_fifo(path: Path) -> Path:
    """``path`` replaced by a FIFO of the same name."""
    path.unlink()
    os.mkfifo(path)
    return path


def run_process(argv: list, env: dict | None = None, **kwargs) -> subprocess.CompletedProcess:
    """``herdstudio ARGV`` as a real process of this tree, killed after ``TIMEOUT`` s."""
    root = str(Path(__file__).resolve().parents[2])
    env = {**os.environ, **(env or {}), "PYTHONPATH": root}
    return subprocess.run(
        [sys.executable, "-m", "herdstudio", *map(str, argv)],
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        env=env,
        **kwargs,
    )

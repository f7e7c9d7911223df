"""No output over the project's own files, its photos or a command's inputs (issue 23).

Cases that must be refused, then outputs that must succeed without touching the user's
files.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from factories.hostile import Cases, Scene, check_refused, run_main, weird_template

from herdstudio.core.project.disk.io import save_project

cases = Cases()
case, project_edit = cases.case, cases.project_edit


# -- round 3 (issue 23): no output over the project, its photos or the command's inputs
def _anim_photo(scene: Scene) -> Path:
    return scene.anim / json.loads((scene.anim / "project.json").read_text())["views"][0]["image"]


def _first_mask(scene: Scene) -> Path:
    return scene.project / scene.document()["snapshots"][0]["mask"]


def _project_cut(scene: Scene, *more) -> list:
    return ["cut", "--project", scene.project, "--rect", "2,2,20,20", *more]


def _plain_cut(scene: Scene, *more) -> list:
    return ["cut", scene.photo, "--rect", "2,2,20,20", "--out", scene.tmp / "m.png", *more]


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
        lambda s: _plain_cut(s, "--overlay", s.photo),
        r"--overlay .*top\.png: refusing .*an input of this command",
    ),
    "cut --overlay over the --out mask": (
        lambda s: _plain_cut(s, "--overlay", s.tmp / "m.png"),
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


@pytest.mark.parametrize("name", list(cases))
def test_hostile_input(scene, capsys, name):
    check_refused(scene, capsys, *cases[name])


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
    from herdstudio.core.pose.template_json import load_template

    template = load_template(weird_template(scene, joint))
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


def test_no_case_went_missing():
    assert len(cases) >= 19

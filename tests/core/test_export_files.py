"""export_project: all formats, other files kept, atomic replacement, escaped names."""

from __future__ import annotations

import dataclasses
import json
import os

import pytest
from export_checks import check_previews, check_sheet
from factories.export_synth import synthetic_project

from herdstudio.core.errors import Cancelled, ExportError
from herdstudio.core.export import folder as export_module
from herdstudio.core.export.folder import FORMATS, MANIFEST, export_project, parse_formats
from herdstudio.core.project.model import Cycle

ALL_FILES = {
    "sprites.png",
    "sprites.json",
    "preview.gif",
    "preview.apng",
    "player.html",
    "poses.json",
    "sprites.tres",
}


@pytest.fixture
def project(tmp_path):
    return synthetic_project(tmp_path / "photos", views=(("side", 5, "half"), ("top", 4, "full")))


def test_all_formats_by_default(project, tmp_path):
    steps = []
    result = export_project(project, tmp_path / "out", progress=lambda d, t: steps.append((d, t)))
    names = set(result.files)
    assert names >= ALL_FILES
    assert {f for f in names if f.startswith("frames/")} == {
        *(f"frames/side_{i:02d}.png" for i in range(5)),
        *(f"frames/top_{i:02d}.png" for i in range(4)),
    }
    assert all((tmp_path / "out" / f).is_file() for f in names)
    assert steps[-1][0] == steps[-1][1] and [d for d, _ in steps] == sorted(d for d, _ in steps)
    manifest = json.loads((tmp_path / "out" / MANIFEST).read_text())
    assert manifest["files"] == sorted(names)
    assert not [p for p in (tmp_path / "out").iterdir() if p.name.startswith(".herdtmp")]
    check_sheet(tmp_path / "out")
    check_previews(tmp_path / "out")


def test_other_files_survive_and_stale_outputs_go(project, tmp_path):
    out = tmp_path / "out"
    (out / "frames").mkdir(parents=True)
    (out / "notes.txt").write_text("mine")
    (out / "frames" / "sketch.png").write_bytes(b"not ours")
    export_project(project, out)
    first = (out / "sprites.json").read_bytes()
    # the cycle gets shorter: its old last frame file must go, the user's files stay
    cycle = project.cycles["side"]
    project.cycles["side"] = dataclasses.replace(cycle, order=cycle.order[:3])
    result = export_project(project, out)
    assert "frames/side_04.png" in result.removed and "frames/side_03.png" in result.removed
    assert not (out / "frames" / "side_04.png").exists()
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "frames" / "sketch.png").read_bytes() == b"not ours"
    assert (out / "sprites.json").read_bytes() != first


def test_a_failed_export_leaves_the_old_one_untouched(project, tmp_path, monkeypatch):
    out = tmp_path / "out"
    export_project(project, out)
    project.parameters = dataclasses.replace(project.parameters, fps=5.0)  # new bytes everywhere
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}

    real_replace = os.replace
    calls = []

    def failing_replace(src, dst):
        calls.append(dst)
        if len(calls) == 7:  # in the middle of the swap
            raise OSError(28, "No space left on device")
        return real_replace(src, dst)

    monkeypatch.setattr(export_module.os, "replace", failing_replace)
    with pytest.raises(ExportError, match="No space left"):
        export_project(project, out)
    after = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert after == before
    assert not [p for p in out.iterdir() if p.name.startswith(".herdtmp")]


def test_cancelling_writes_nothing(project, tmp_path):
    def cancel(done, total):
        if done == 3:
            raise Cancelled("stop")

    with pytest.raises(Cancelled):
        export_project(project, tmp_path / "out", progress=cancel)
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_project_names_are_escaped_everywhere(tmp_path):
    evil = '</script><img src=x onerror="alert(1)">&"side"'
    project = synthetic_project(tmp_path / "p", views=((evil, 3, "half"), ("../top", 3, "full")))
    result = export_project(project, tmp_path / "out")
    page = (tmp_path / "out" / "player.html").read_text()
    assert "</script><img" not in page and 'onerror="alert' not in page
    assert page.count("</script>") == 2  # the data block and the player script only
    data = json.loads((tmp_path / "out" / "sprites.json").read_text())
    assert data["meta"]["frameTags"][0]["name"] == evil
    poses = json.loads((tmp_path / "out" / "poses.json").read_text())
    assert poses["views"][0]["id"] == evil
    tres = (tmp_path / "out" / "sprites.tres").read_text()
    assert '&"\\u003c/script' in tres or '&"</script>' in tres
    assert all(not f.startswith("..") and "/.." not in f for f in result.files)
    assert not (tmp_path / "top_00.png").exists()


def test_formats_can_be_chosen(project, tmp_path):
    result = export_project(project, tmp_path / "out", formats="sheet,player")
    assert set(result.files) == {"sprites.png", "sprites.json", "player.html"}
    assert parse_formats(None) == FORMATS == parse_formats(["all"])
    with pytest.raises(ExportError, match="unknown export format"):
        parse_formats(["sheet", "psd"])


def test_bad_targets_and_empty_projects_are_refused(project, tmp_path):
    target = tmp_path / "file.txt"
    target.write_text("x")
    with pytest.raises(ExportError, match="is a file"):
        export_project(project, target)
    project.cycles.clear()
    with pytest.raises(ExportError, match="no ordered cycle"):
        export_project(project, tmp_path / "out")


def test_missing_photo_is_noted(tmp_path):
    project = synthetic_project(tmp_path / "p", views=(("side", 3, "half"),), write_photos=False)
    result = export_project(project, tmp_path / "out", formats=["sheet"])
    assert result.notes and "silhouettes" in result.notes[0]


def test_a_view_without_a_cycle_is_left_out(project, tmp_path):
    del project.cycles["top"]
    project.link = None
    result = export_project(project, tmp_path / "out", formats=["frames"])
    assert result.views == ("side",)
    assert isinstance(project.cycles["side"], Cycle)

"""``herdstudio run`` and ``herdstudio export`` end to end, on the README's example.

``herdstudio run examples/muybridge-gallop --export OUT`` is the README's first command:
it must work on a fresh install, its outputs must pass the export checks, and a second
run must reuse every cached result. The example is copied to tmp_path first, so the
test never writes into the repository.
"""

from __future__ import annotations

import contextlib
import io
import json
import shutil
from pathlib import Path

import pytest
from export_checks import check_previews, check_sheet
from factories.export_synth import synthetic_project

from herdstudio.cli import main
from herdstudio.core.pipeline import run_pipeline
from herdstudio.core.project.disk.io import load_project, save_project

REPO = Path(__file__).resolve().parent.parent
EXAMPLE = REPO / "examples" / "muybridge-gallop"


@pytest.fixture(scope="module")
def example_run(tmp_path_factory):
    """The example copied out, run once with --export (stdout kept)."""
    if not (EXAMPLE / "project.json").is_file():
        pytest.fail(f"the README's example project is missing: {EXAMPLE}/project.json")
    folder = tmp_path_factory.mktemp("example")
    project = folder / "muybridge-gallop"
    shutil.copytree(EXAMPLE, project)
    out = folder / "out"
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        code = main(["run", str(project), "--export", str(out)])
    return project, out, code, stdout.getvalue()


@pytest.mark.slow
def test_run_with_export_works_and_passes_the_checks(example_run):
    project, out, code, text = example_run
    assert code == 0, text
    assert "exported" in text
    for name in ("sprites.png", "sprites.json", "preview.gif", "preview.apng", "player.html"):
        assert (out / name).is_file(), name
    assert (out / "poses.json").is_file() and (out / "sprites.tres").is_file()
    check_sheet(out)
    check_previews(out)
    poses = json.loads((out / "poses.json").read_text())
    assert all(f["fit"] is not None for v in poses["views"] for f in v["frames"])


@pytest.mark.slow
def test_second_run_reuses_every_cached_result(example_run, capsys):
    project, _, code, _ = example_run
    assert code == 0
    report = run_pipeline(load_project(project))
    assert report.records, "the pipeline did nothing"
    computed = [r for r in report.records if r.action == "computed" and r.step != "sprites"]
    assert computed == [], computed
    assert report.count("reused") >= 3 and report.saved is None
    assert main(["run", str(project)]) == 0
    assert "nothing changed: not saved" in capsys.readouterr().out


def test_export_command_writes_the_chosen_formats(tmp_path, capsys):
    project = synthetic_project(tmp_path / "photos", views=(("side", 4, "half"),))
    save_project(project, tmp_path / "p.herd")
    code = main(["export", str(tmp_path / "p.herd"), str(tmp_path / "out"), "--formats", "sheet"])
    out = capsys.readouterr().out
    assert code == 0
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        ".herdstudio-export.json",
        "sprites.json",
        "sprites.png",
    ]
    assert "exported 2 files (side)" in out


def test_export_errors_are_one_line_with_exit_code_2(tmp_path, capsys):
    project = synthetic_project(tmp_path / "photos", views=(("side", 4, "half"),))
    project.cycles.clear()
    save_project(project, tmp_path / "p.herd")
    assert main(["export", str(tmp_path / "p.herd"), str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no ordered cycle" in err[0]
    assert main(["export", str(tmp_path / "p.herd"), str(tmp_path / "o"), "--formats", "psd"]) == 2
    assert "unknown export format" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.browser
def test_the_example_export_plays_in_chromium_and_phaser(example_run, tmp_path):
    from browser.cdp import Browser, find_chromium
    from browser.checks import PHASER, check_phaser, check_player

    _, out, code, _ = example_run
    assert code == 0
    binary = find_chromium()
    if binary is None:
        pytest.skip("headless Chromium not found: install Debian's 'chromium' (.ci/setup-browser)")
    with Browser(binary) as browser:
        check_player(browser, out, views=len(json.loads((out / "poses.json").read_text())["views"]))
        if not PHASER.is_file():
            pytest.skip(f"Phaser not installed at {PHASER}: run 'npm ci' in tests/js")
        check_phaser(browser, out, PHASER, tmp_path)

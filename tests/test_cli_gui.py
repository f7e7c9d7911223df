import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from herdstudio.cli import main

REPO = Path(__file__).resolve().parent.parent


def make_project(tmp_path: Path) -> Path:
    from herdstudio.core.project.disk import io as project_io
    from herdstudio.core.project.model import Snapshot

    photo = tmp_path / "herd.png"
    image = np.full((120, 200, 3), 200, np.uint8)
    image[40:80, 30:90] = (60, 40, 30)
    Image.fromarray(image).save(photo)
    project = project_io.new_project([photo])
    mask = np.ones((40, 60), bool)
    project.snapshots["s01"] = Snapshot(id="s01", view="side", mask=mask, bbox=(30, 40, 60, 40))
    return project_io.save_project(project, tmp_path / "tiny.herd")


def make_herd_project(tmp_path: Path, count: int = 3) -> Path:
    """A project with ``count`` cut-out ellipses of different shapes, no results yet."""
    from herdstudio.core.project.disk import io as project_io
    from herdstudio.core.project.model import Snapshot

    photo = tmp_path / "herd.png"
    image = np.full((120, 80 * count, 3), 200, np.uint8)
    yy, xx = np.mgrid[0:40, 0:60]
    masks = []
    for i in range(count):
        a = 0.6 + 0.15 * i
        masks.append(((xx - 30) / (28 * a)) ** 2 + ((yy - 20) / (18 / a)) ** 2 < 1)
        image[40:80, 10 + 80 * i : 70 + 80 * i][masks[-1]] = (60, 40, 30)
    Image.fromarray(image).save(photo)
    project = project_io.new_project([photo])
    for i, mask in enumerate(masks):
        sid = f"s{i:02d}"
        bbox = (10 + 80 * i, 40, 60, 40)
        project.snapshots[sid] = Snapshot(id=sid, view="side", mask=mask, bbox=bbox)
    return project_io.save_project(project, tmp_path / "herd.herd")


def folder_bytes(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def run_gui(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    env.pop("DISPLAY", None)
    command = [sys.executable, "-m", "herdstudio", "gui", *args]
    return subprocess.run(command, env=env, cwd=REPO, capture_output=True, timeout=120)


def test_screenshot_renders_the_window_offscreen(tmp_path):
    project = make_project(tmp_path)
    out = tmp_path / "shots" / "cut.png"
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    env.pop("DISPLAY", None)
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "herdstudio",
            "gui",
            str(project),
            "--panel",
            "cut",
            "--screenshot",
            str(out),
        ],
        env=env,
        cwd=REPO,
        capture_output=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr.decode()[-3000:]
    with Image.open(out) as shot:
        assert shot.size[0] >= 1000 and shot.size[1] >= 600
        pixels = np.asarray(shot.convert("RGB"))
    assert pixels.std() > 10  # not a blank image


def test_missing_project_is_a_one_line_error(tmp_path, capsys):
    assert main(["gui", str(tmp_path / "nowhere"), "--screenshot", str(tmp_path / "x.png")]) == 2
    assert "no such project" in capsys.readouterr().err


def test_screenshot_must_be_a_png(tmp_path, capsys):
    project = make_project(tmp_path)
    assert main(["gui", str(project), "--screenshot", str(tmp_path / "x.jpg")]) == 2
    assert ".png" in capsys.readouterr().err


def test_panel_choice_is_checked(tmp_path):
    with pytest.raises(SystemExit):
        main(["gui", "--panel", "nonsense"])


@pytest.mark.slow
def test_screenshot_computes_the_fits_without_writing_into_the_project(tmp_path):
    project = make_herd_project(tmp_path)
    before = folder_bytes(project)
    out = tmp_path / "playback.png"
    result = run_gui(str(project), "--panel", "playback", "--screenshot", str(out))
    assert result.returncode == 0, result.stderr.decode()[-3000:]
    assert out.is_file()
    assert folder_bytes(project) == before


def test_screenshot_reports_a_failing_step_and_still_renders(tmp_path, monkeypatch, capsys):
    from herdstudio.core.errors import FitError
    from herdstudio.core.pose import posing

    def broken_fit(project, snapshot_id, *, progress=None):
        raise FitError(f"snapshot {snapshot_id}: the template does not fit")

    monkeypatch.setattr(posing, "compute_fit", broken_fit)
    for name in ("HERDSTUDIO_SETTINGS", "HERDSTUDIO_RECOVERY_DIR", "QT_QPA_PLATFORM"):
        monkeypatch.setenv(name, os.environ.get(name, ""))  # restored after the command
    project = make_herd_project(tmp_path)
    before = folder_bytes(project)
    out = tmp_path / "skeleton.png"
    assert main(["gui", str(project), "--panel", "skeleton", "--screenshot", str(out)]) == 0
    err = capsys.readouterr().err
    assert "partial results" in err and "the template does not fit" in err
    with Image.open(out) as shot:
        assert np.asarray(shot.convert("RGB")).std() > 10
    assert folder_bytes(project) == before  # the distances and cycle it computed are not saved

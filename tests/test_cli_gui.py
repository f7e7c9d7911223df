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
    from herdstudio.core import project_io
    from herdstudio.core.model import Snapshot

    photo = tmp_path / "herd.png"
    image = np.full((120, 200, 3), 200, np.uint8)
    image[40:80, 30:90] = (60, 40, 30)
    Image.fromarray(image).save(photo)
    project = project_io.new_project([photo])
    mask = np.ones((40, 60), bool)
    project.snapshots["s01"] = Snapshot(id="s01", view="side", mask=mask, bbox=(30, 40, 60, 40))
    return project_io.save_project(project, tmp_path / "tiny.herd")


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

"""A window opened on the skeleton panel shows the fit over the photo, framed, once it is read.

The photo is read in the background; the fit page first shows the mask alone and must
catch up when the photo arrives (it did not when the thumbnails' photo came first).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from factories.shell_helpers import EXAMPLE
from PySide6.QtCore import QRectF


@pytest.mark.slow
@pytest.mark.skipif(not (EXAMPLE / "project.json").is_file(), reason=f"{EXAMPLE} not made yet")
def test_opened_on_the_skeleton_panel_the_fit_shows_the_photo_framed(qtbot, tmp_path, monkeypatch):
    from herdstudio.gui.app import application, open_window

    monkeypatch.setenv("HERDSTUDIO_SETTINGS", str(tmp_path / "settings.ini"))
    monkeypatch.setenv("HERDSTUDIO_RECOVERY_DIR", str(tmp_path / "recovery"))
    project = shutil.copytree(EXAMPLE, tmp_path / "gallop")
    assert application() is not None
    window = open_window(Path(project), "skeleton")
    qtbot.addWidget(window)
    window.resize(1400, 860)
    window.show()
    canvas = window.panels["skeleton"].fit_page.canvas
    qtbot.waitUntil(lambda: canvas.image_size() != (0, 0), timeout=20000)
    width, height = canvas.image_size()
    qtbot.waitUntil(
        lambda: (
            canvas.mapToScene(canvas.viewport().rect())
            .boundingRect()
            .adjusted(-2, -2, 2, 2)
            .contains(QRectF(0, 0, width, height))
        ),
        timeout=5000,
    )
    window.runner.wait(20000)

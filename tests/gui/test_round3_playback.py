"""Issue 22 (9): an Aseprite-like preview: whole-pixel zoom (nearest neighbour), a
transparency checkerboard, and an onion skin of 1-3 frames either side."""

import pytest
from factories.shell_helpers import shown_playback_panel
from factories.synthetic_projects import two_view_project
from PySide6.QtCore import Qt
from PySide6.QtGui import QColor
from PySide6.QtTest import QTest

from herdstudio.gui.panels.playback_panel import ONION_OPACITY
from herdstudio.gui.panels.sprite_stage import CHECKER
from herdstudio.gui.session import Session


@pytest.fixture
def panel(qtbot, tmp_path):
    session = Session(two_view_project(tmp_path / "proj", 6, 4))
    panel, runner = shown_playback_panel(qtbot, session, (1200, 700))
    yield panel
    runner.wait(30000)


def test_onion_skin_range_shows_up_to_three_frames_either_side(qtbot, panel):
    stage, controls = panel.stages["side"], panel.controls
    qtbot.mouseClick(controls.onion, Qt.MouseButton.LeftButton)
    assert len(stage.layers) == 3
    controls.onion_range.setFocus()
    QTest.keyClick(controls.onion_range, Qt.Key.Key_Up)
    assert controls.onion_range.value() == 2
    opacities = [round(o, 3) for _image, o in stage.layers]
    assert opacities == [round(ONION_OPACITY / 2, 3)] * 2 + [ONION_OPACITY] * 2 + [1.0]
    QTest.keyClick(controls.onion_range, Qt.Key.Key_Up)
    QTest.keyClick(controls.onion_range, Qt.Key.Key_Up)  # 3 is the most
    assert controls.onion_range.value() == 3
    assert len(stage.layers) == 6  # 6 frames: the frame 3 away is one frame, shown once
    frames = panel.playback.tracks[0].frames
    shown = [image for image, _ in stage.layers]
    assert len({id(i) for i in shown}) == len(frames)


def test_whole_pixel_zoom_and_the_checkerboard(qtbot, panel):
    stage, controls = panel.stages["side"], panel.controls
    controls.zoom.setCurrentIndex(controls.zoom.findData(2))
    assert stage.zoom == 2
    target = stage.target_rect()
    assert target.width() == 2 * stage.canvas_size.width()
    image = stage.grab().toImage()
    corner = QColor(image.pixel(int(target.left()) + 2, int(target.top()) + 2))
    greys = {c.name() for c in CHECKER}
    assert corner.name() in greys  # transparency shows the checkerboard
    x0, y0 = int(target.left()), int(target.top())
    found = set()
    for y in range(y0, min(y0 + 40, image.height())):
        for x in range(x0, min(x0 + 40, image.width())):
            found.add(QColor(image.pixel(x, y)).name())
    assert greys <= found  # both squares
    controls.zoom.setCurrentIndex(controls.zoom.findData(0))
    assert stage.zoom == 0

import numpy as np
import pytest
from factories.shell_helpers import shown_playback_panel
from factories.synthetic_projects import two_view_project
from PySide6.QtCore import Qt

from herdstudio.gui.panels.playback_panel import PlaybackPanel
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner


@pytest.fixture
def panel(qtbot, tmp_path):
    session = Session(two_view_project(tmp_path / "proj", 6, 4))
    panel, runner = shown_playback_panel(qtbot, session)
    yield panel
    runner.wait(30000)


def _tick(qtbot, panel) -> None:
    """Let the play timer fire once (event-driven, not a fixed sleep: a busy machine may
    run a 60 ms wait before the timer's first tick); a paused panel has none to wait for."""
    if panel.timer.isActive():
        with qtbot.waitSignal(panel.timer.timeout, timeout=5000):
            pass
    qtbot.wait(1)


def _index(panel, view="side"):
    return panel.current.views[view].index


def test_play_advances_the_shown_frame_with_time(qtbot, panel):
    fps = panel.playback.fps
    assert _index(panel) == 0
    qtbot.mouseClick(panel.controls.play_button, Qt.MouseButton.LeftButton)
    assert panel.playing and panel.controls.play_button.text() == "Pause"
    panel.clock.now += 1.01 / fps
    _tick(qtbot, panel)
    assert _index(panel) == 1
    panel.clock.now += 2 / fps
    _tick(qtbot, panel)
    assert _index(panel) == 3
    assert panel.stages["side"].caption == "frame 4/6"
    # the top view (4 frames) covers its own cycle in the same period: in sync
    assert panel.current.views["top"].index == 2
    qtbot.mouseClick(panel.controls.play_button, Qt.MouseButton.LeftButton)
    panel.clock.now += 5 / fps
    _tick(qtbot, panel)
    assert _index(panel) == 3 and not panel.playing


def test_speed_changes_the_rate(qtbot, panel):
    fps = panel.playback.fps
    panel.controls.speed.setValue(2.0)
    qtbot.mouseClick(panel.controls.play_button, Qt.MouseButton.LeftButton)
    panel.clock.now += 1.01 / fps
    _tick(qtbot, panel)
    assert _index(panel) == 2
    panel.controls.speed.setValue(0.5)  # no jump when the speed changes
    assert _index(panel) == 2
    panel.clock.now += 1.01 / fps
    _tick(qtbot, panel)
    assert _index(panel) == 2
    panel.clock.now += 1.01 / fps
    _tick(qtbot, panel)
    assert _index(panel) == 3


def test_view_angle_slider_switches_and_blends_the_views(qtbot, panel):
    assert panel.controls.angle.isEnabled() and panel.controls.angle.maximum() == 90
    panel.controls.angle.setFocus()
    qtbot.keyClick(panel.controls.angle, Qt.Key.Key_Home)
    mix = panel.playback.view_mix(panel.controls.angle.value())
    assert mix.weights["side"] == 1.0 and panel.blend_stage.caption == "side 100%"
    qtbot.keyClick(panel.controls.angle, Qt.Key.Key_End)
    assert panel.controls.angle.value() == 90
    assert panel.blend_stage.caption == "top 100%"
    panel.controls.angle.setValue(45)
    assert "side 50%" in panel.blend_stage.caption and "top 50%" in panel.blend_stage.caption


def test_scrub_and_step_move_through_the_cycle(qtbot, panel):
    panel.controls.scrub.setValue(500)
    assert _index(panel) == 3
    panel.setFocus()
    qtbot.keyClick(panel, Qt.Key.Key_Right)
    assert _index(panel) == 4
    qtbot.keyClick(panel, Qt.Key.Key_Left)
    qtbot.keyClick(panel, Qt.Key.Key_Left)
    assert _index(panel) == 2


def test_dissolve_inbetweens_blend_toward_the_next_frame(qtbot, panel):
    panel.controls.inbetween.setCurrentIndex(panel.controls.inbetween.findData("dissolve"))
    panel.seek_phase(0.5 / 6)
    frame = panel.current.views["side"]
    assert frame.next_index == 1 and 0.4 < frame.blend < 0.6
    assert not panel.stages["side"].layers[0][0].isNull()


@pytest.mark.slow
def test_skeleton_overlay_follows_the_checkbox(qtbot, tmp_path):
    from factories.synthetic_projects import horse_project

    from herdstudio.core.pose import posing
    from herdstudio.core.project.model import Cycle

    project = horse_project(tmp_path / "horse", 2)
    for sid in project.snapshots:
        project.fits[sid] = posing.compute_fit(project, sid)
    project.cycles["side"] = Cycle("side", ("h01", "h02"), "full", 0.0, {}, (), ("h01", "h02"), "")
    panel = PlaybackPanel(Session(project), JobRunner())
    qtbot.addWidget(panel)
    panel.show()
    qtbot.waitUntil(lambda: panel.playback is not None, timeout=20000)
    assert not panel.blend_box.isVisible()  # one view: no 2.5D view
    assert panel.stages["side"].outlines == []
    qtbot.mouseClick(panel.controls.overlay, Qt.MouseButton.LeftButton)
    outlines = panel.stages["side"].outlines
    joints = len(panel.stages["side"].joints)
    assert len(outlines) > 10 and joints == len(posing.view_template(project, "side").names)
    # the skeleton's body (where the legs attach) sits on the sprites' common anchor
    from herdstudio.core.animate.alignment import fit_body_centre

    anchor = panel.sets["side"].anchor_xy
    joints_xy = np.array([[p.x(), p.y()] for p in panel.stages["side"].joints])
    centre = fit_body_centre(posing.view_template(project, "side"), joints_xy)
    assert abs(centre[0] - anchor[0]) < 0.5 and abs(centre[1] - anchor[1]) < 0.5
    qtbot.mouseClick(panel.controls.overlay, Qt.MouseButton.LeftButton)
    assert panel.stages["side"].outlines == []


def test_morph_inbetweens_are_prepared_in_the_background(qtbot, panel):
    panel.controls.inbetween.setCurrentIndex(panel.controls.inbetween.findData("morph"))
    # wait for the morphs themselves: another job (a view's sprites) may finish first
    qtbot.waitUntil(lambda: bool(panel.images.morphs), timeout=30000)
    assert panel.images.morphs  # every step's in-betweens, from core.morph
    panel.seek_phase(0.5 / 6)
    frame = panel.current.views["side"]
    assert frame.blend == pytest.approx(0.5, abs=0.05)
    key = ("side", frame.snapshot_id, frame.next_snapshot_id, 2)
    shown = panel.stages["side"].layers[0][0]
    from herdstudio.gui.imaging import to_qimage

    assert shown == to_qimage(panel.images.morphs[key])


def test_clicking_a_frame_of_the_filmstrip_shows_it(qtbot, panel):
    strip = panel.filmstrip
    assert strip.ids() == panel.playback.tracks[0].frames
    qtbot.mouseClick(
        strip.viewport(),
        Qt.MouseButton.LeftButton,
        pos=strip.visualItemRect(strip.item(4)).center(),
    )
    assert _index(panel) == 4 and strip.currentRow() == 4


def test_doubtful_frames_are_marked_in_the_filmstrip(qtbot):
    from PySide6.QtGui import QPixmap

    from herdstudio.gui.panels.playback_frames import DOUBTFUL_COLOR, filmstrip_entries

    def thumb(_sid: str) -> QPixmap:
        pixmap = QPixmap(40, 30)
        pixmap.fill()
        return pixmap

    entries = filmstrip_entries(("a", "b"), thumb, {"b": "no clear trunk in the silhouette"})
    assert [e[1] for e in entries] == ["1", "2 !"]
    assert "no clear trunk" in entries[1][3] and entries[0][3] == "a"
    corner = entries[1][2].toImage().pixelColor(1, 1)
    assert corner == DOUBTFUL_COLOR and entries[0][2].toImage().pixelColor(1, 1) != DOUBTFUL_COLOR


def test_onion_skin_shows_the_previous_and_next_frames_faintly(qtbot, panel):
    stage = panel.stages["side"]
    assert len(stage.layers) == 1
    qtbot.mouseClick(panel.controls.onion, Qt.MouseButton.LeftButton)
    assert panel.controls.onion.isChecked()
    assert len(stage.layers) == 3  # previous, next, then the frame itself on top
    assert [round(opacity, 2) for _image, opacity in stage.layers] == [0.28, 0.28, 1.0]
    frames = panel.playback.tracks[0].frames
    images = panel.images
    current = panel.current.views["side"]
    assert stage.layers[-1][0] is images.frame(current, "none")
    # stepping on moves the ghosts with it
    qtbot.keyClick(panel, Qt.Key.Key_Right)
    assert panel.current.views["side"].index == 1 and len(frames) == 6
    assert len(stage.layers) == 3
    qtbot.mouseClick(panel.controls.onion, Qt.MouseButton.LeftButton)
    assert len(stage.layers) == 1

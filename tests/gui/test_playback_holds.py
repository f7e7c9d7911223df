"""Issue 22: hold a frame in the playback panel (Aseprite's frame duration), undo it, export it;
and the panel refreshes through the one refresh-when-shown mechanism (``DeferredRefresh``)."""

from __future__ import annotations

import itertools
import json

import pytest
from factories.synthetic_projects import two_view_project
from PIL import Image
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QWidget

from herdstudio.gui.edits import delete_snapshots
from herdstudio.gui.export_dialog import ExportDialog
from herdstudio.gui.panels.deferred import DeferredRefresh
from herdstudio.gui.panels.playback_panel import PlaybackPanel
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner

STEP_MS = 1000 / 12  # the project's 12 fps


@pytest.fixture
def panel(qtbot, tmp_path):
    session = Session(two_view_project(tmp_path / "proj", 6, 4))
    runner = JobRunner()
    panel = PlaybackPanel(session, runner)
    qtbot.addWidget(panel)
    panel.resize(1200, 700)
    panel.show()
    qtbot.waitUntil(lambda: panel.playback is not None, timeout=20000)
    yield panel
    runner.wait(30000)


def click_frame(qtbot, panel, row: int) -> None:
    strip = panel.filmstrip
    rect = strip.visualItemRect(strip.item(row))
    qtbot.mouseClick(strip.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())


def type_hold(qtbot, panel, text: str) -> None:
    box = panel.controls.hold
    qtbot.mouseClick(box.lineEdit(), Qt.MouseButton.LeftButton)
    box.lineEdit().selectAll()
    QTest.keyClicks(box.lineEdit(), text)
    QTest.keyClick(box.lineEdit(), Qt.Key.Key_Return)


def cumulative(edges_ms: list[float], unit: int) -> list[int]:
    """Durations between ``edges_ms`` rounded cumulatively to ``unit`` ms."""
    rounded = [unit * round(e / unit) for e in edges_ms]
    return [b - a for a, b in itertools.pairwise(rounded)]


def test_hold_frame_two_undo_redo_and_export(qtbot, panel, tmp_path):
    session, controls = panel.session, panel.controls
    click_frame(qtbot, panel, 1)
    frame = panel.current.views["side"]
    assert frame.index == 1 and controls.hold.isEnabled()
    assert controls.hold.value() == 1.0 and controls.hold_ms.text() == "83 ms"
    assert controls.hold_view.isVisible() and controls.hold_view.currentText() == "side"
    held = frame.snapshot_id

    type_hold(qtbot, panel, "2")
    assert session.project.holds == {held: 2.0}
    name = session.project.snapshots[held].name or held
    assert session.undo_stack.undoText() == f"Hold {name} ×2"
    qtbot.waitUntil(lambda: panel.playback.tracks[0].holds == (1, 2, 1, 1, 1, 1))
    assert panel.playback.period == pytest.approx(7 / 12)
    assert panel.current.views["side"].snapshot_id == held  # still on the held frame
    assert controls.hold.value() == 2.0 and controls.hold_ms.text() == "167 ms"
    assert panel.filmstrip.item(1).text() == "2 ×2"  # the filmstrip shows the hold

    session.undo_stack.undo()
    assert session.project.holds == {}
    qtbot.waitUntil(lambda: panel.playback.period == pytest.approx(6 / 12))
    assert controls.hold.value() == 1.0
    session.undo_stack.redo()
    assert session.project.holds == {held: 2.0}
    qtbot.waitUntil(lambda: controls.hold.value() == 2.0)
    panel.setFocus()
    QTest.keyClick(panel, Qt.Key.Key_Right)  # the next frame is not held
    assert panel.current.views["side"].index == 2 and controls.hold.value() == 1.0

    out = tmp_path / "out"
    dialog = ExportDialog(session, panel.runner, settings=panel.export_settings())
    qtbot.addWidget(dialog)
    dialog.folder.clear()
    qtbot.keyClicks(dialog.folder, str(out))
    with qtbot.waitSignal(panel.runner.finished, timeout=60000):
        qtbot.mouseClick(dialog.export_button, Qt.MouseButton.LeftButton)
    assert dialog.result is not None, dialog.message.text()
    sheet = json.loads((out / "sprites.json").read_text())
    side = [f["duration"] for f in sheet["frames"].values()][:6]
    assert side == cumulative([STEP_MS * c for c in (0, 1, 3, 4, 5, 6, 7)], 1)
    assert side[1] == 2 * side[0] + 1  # 167 ms against 83
    top = [f["duration"] for f in sheet["frames"].values()][6:]
    assert sum(top) == sum(side) == 583  # the top view spreads over the longer period
    # the GIF changes whenever either view does: side at 0 1 3 4 5 6, top at k * 7/4 steps
    changes = sorted({0, 1, 3, 4, 5, 6} | {k * 7 / 4 for k in range(4)}) + [7]
    with Image.open(out / "preview.gif") as gif:
        delays = []
        for k in range(gif.n_frames):
            gif.seek(k)
            delays.append(gif.info["duration"])
    assert delays == cumulative([STEP_MS * c for c in changes], 10)
    page = (out / "player.html").read_text()
    start = page.index('id="herd-data">') + len('id="herd-data">')
    data = json.loads(page[start : page.index("</script>", start)])
    assert data["views"][0]["steps"] == [1, 2, 1, 1, 1, 1]
    assert data["views"][1]["steps"] == [1, 1, 1, 1]
    assert data["period"] == pytest.approx(7 / 12)


def test_the_hold_box_is_for_a_paused_frame_and_for_the_chosen_view(qtbot, panel):
    controls = panel.controls
    qtbot.mouseClick(controls.play_button, Qt.MouseButton.LeftButton)
    assert panel.playing and not controls.hold.isEnabled()
    qtbot.mouseClick(controls.play_button, Qt.MouseButton.LeftButton)
    assert controls.hold.isEnabled()
    panel.seek_phase(panel.playback.step_start("top", 2))
    controls.hold_view.setCurrentIndex(controls.hold_view.findText("top"))
    type_hold(qtbot, panel, "1.5")
    top_frame = panel.playback.tracks[1].frames[2]
    assert panel.session.project.holds == {top_frame: 1.5}
    qtbot.waitUntil(lambda: panel.playback.tracks[1].holds == (1, 1, 1.5, 1))
    assert panel.playback.period == pytest.approx(6 / 12)  # only the first view sets it
    assert panel.current.views["top"].index == 2


def test_deleting_a_held_snapshot_drops_its_hold_and_undo_brings_it_back(qtbot, panel):
    session = panel.session
    sid = panel.playback.tracks[0].frames[2]
    session.edit("Hold", [("holds", sid, 2.0)])
    delete_snapshots(session, [sid])
    assert sid not in session.project.holds
    session.undo_stack.undo()
    assert session.project.holds == {sid: 2.0}


def test_a_hidden_panel_retimes_once_when_shown(qtbot, panel):
    session = panel.session
    panel.hide()
    sid = panel.playback.tracks[0].frames[0]
    session.edit("Hold", [("holds", sid, 3.0)])
    qtbot.wait(5)
    assert panel.playback.period == pytest.approx(6 / 12)  # hidden: nothing rebuilt yet
    panel.show()
    qtbot.waitUntil(lambda: panel.playback.period == pytest.approx(8 / 12))


def test_deferred_refresh_coalesces_the_requests_of_one_edit(qtbot):
    widget = QWidget()
    qtbot.addWidget(widget)
    calls: list[bool] = []
    deferred = DeferredRefresh(widget, calls.append, coalesce=True)
    widget.show()
    deferred.request()
    deferred.request(full=True)
    assert calls == [] and deferred.pending
    qtbot.waitUntil(lambda: calls == [True])
    widget.hide()
    deferred.request()
    qtbot.wait(5)
    assert calls == [True]
    widget.show()
    assert calls == [True, False]
    immediate = DeferredRefresh(widget, calls.append)
    immediate.request(full=True)
    assert calls == [True, False, True]

"""The cut's flags in the cut panel: the status line and the snapshot list's badge judge
the same snapshot the same way (its fill measured in the rectangle it was cut from, the
herd's too), and that rectangle survives undo, redo, edit again and a save and load."""

from __future__ import annotations

import numpy as np
import pytest
from factories.herd_synth import herd_photo
from factories.shell_helpers import drag, line, one_view_project, shown_cut_panel, write_photo
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest

from herdstudio.core.cut.accept import FLAG_TEXT, SMALL_SHARE
from herdstudio.core.project.disk.io import load_project, save_project
from herdstudio.gui.session import Session


@pytest.fixture
def herd(qtbot, tmp_path):
    image, animals = herd_photo(np.random.default_rng(5), count=4, bush=(70, 110, 50))
    session = Session(one_view_project(write_photo(tmp_path / "herd.png", image)))
    panel, runner = shown_cut_panel(qtbot, session)
    yield panel, [rect for rect, _ in animals]
    runner.wait(5000)


def status_flags(panel) -> tuple[str, ...]:
    """The flags the status line names (in ``FLAG_TEXT`` order)."""
    text = panel.status.text()
    return tuple(flag for flag, words in FLAG_TEXT.items() if words in text)


def badge(panel, snapshot_id: str) -> tuple[tuple[str, ...], str, str]:
    """The list's flags of a snapshot, and its item's text and tooltip."""
    for row in range(panel.snapshots.list.count()):
        item = panel.snapshots.list.item(row)
        if item.data(Qt.ItemDataRole.UserRole) == snapshot_id:
            return panel.snapshots.flags[snapshot_id], item.text(), item.toolTip()
    raise AssertionError(f"{snapshot_id} is not in the list")


def cut(qtbot, panel, rect) -> tuple[int, int, int, int]:
    """Drag ``rect`` with the rectangle tool; the rectangle the cut was made in."""
    x, y, w, h = rect
    QTest.keyClick(panel, Qt.Key.Key_R)
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((x, y), (x + w, y + h)))
    made = panel.controller.draft.result.state.rect
    assert made == pytest.approx(rect, abs=2)  # as dragged, to the mouse's pixel
    return made


def accept(panel) -> str:
    QTest.keyClick(panel.canvas, Qt.Key.Key_Return)
    return panel.snapshots.selected_ids()[0]


def assert_agree(panel, snapshot_id: str) -> tuple[str, ...]:
    """The status line (just after Accept) and the list badge name the same flags."""
    flags, text, tip = badge(panel, snapshot_id)
    assert status_flags(panel) == flags
    assert all(f in text for f in flags) and ("⚠" in text) == bool(flags)
    assert all(FLAG_TEXT[f] in tip for f in flags)
    return flags


def test_status_line_and_list_badge_agree_and_the_rect_survives(qtbot, herd, tmp_path):
    panel, rects = herd
    project = lambda: panel.session.project  # noqa: E731 - set_project swaps it below
    made = cut(qtbot, panel, rects[0])
    first = accept(panel)
    assert project().snapshots[first].cut_rect == made
    cut(qtbot, panel, rects[1])
    second = accept(panel)
    assert assert_agree(panel, second) == ()
    # a cut erased down to its head: tiny in its rectangle, though it fills its own bbox
    made = cut(qtbot, panel, rects[2])
    x, y, w, h = rects[2]
    QTest.keyClick(panel, Qt.Key.Key_E)
    panel.size_box.setValue(30)
    for fy, fx in ((0.5, 1.1), (0.9, 1.1), (0.3, 0.55)):
        drag(panel.canvas, line((x - 10, y + h * fy), (x + w * fx, y + h * fy), n=20))
    head = accept(panel)
    snapshots = project().snapshots
    assert snapshots[head].cut_rect == made
    assert f"cut from a {made[2]}x{made[3]} px rectangle" in badge(panel, head)[2]
    assert "small" in assert_agree(panel, head)
    tight = [snapshots[s].mask.mean() for s in (first, second)]
    assert snapshots[head].mask.mean() > SMALL_SHARE * np.median(tight), (
        "judged in tight boxes the head would not be small: the case the rectangles decide"
    )
    shown = dict(panel.snapshots.flags)
    assert shown[first] == shown[second] == ()
    # undo brings the draft back; redo the snapshot with its rectangle and badge
    stack = panel.session.undo_stack
    stack.undo()
    assert head not in project().snapshots and panel.controller.draft is not None
    stack.redo()
    assert project().snapshots[head].cut_rect == made
    assert panel.snapshots.flags == shown
    # saved and loaded: the same rectangles, the same badges
    folder = save_project(project(), tmp_path / "herd.herd")
    loaded = load_project(folder)
    assert {s.id: s.cut_rect for s in loaded.snapshots.values()} == {
        s.id: s.cut_rect for s in project().snapshots.values()
    }
    with qtbot.waitSignal(panel.image_loaded, timeout=5000):  # the photo is read again
        panel.session.set_project(loaded)
    assert panel.snapshots.flags == shown


def test_edit_again_stores_the_new_rectangle_and_enter_alone_keeps_it(qtbot, herd):
    panel, rects = herd
    cut(qtbot, panel, rects[0])
    sid = accept(panel)
    old = panel.session.project.snapshots[sid]
    panel.snapshots.list.setFocus()
    QTest.keyClick(panel.snapshots.list, Qt.Key.Key_Return)  # edit again, then Enter
    accept(panel)
    assert panel.session.project.snapshots[sid].cut_rect == old.cut_rect
    panel.snapshots.select(sid)
    panel.snapshots.list.setFocus()
    QTest.keyClick(panel.snapshots.list, Qt.Key.Key_Return)  # edit again and re-cut
    panel.canvas.setFocus()
    QTest.keyClick(panel, Qt.Key.Key_3)
    x, y, w, h = old.bbox
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((x + w / 2, y + h / 2), (x + w / 2 + 2, y + h / 2)))
    recut = panel.controller.draft.result.state.rect
    accept(panel)
    snapshot = panel.session.project.snapshots[sid]
    assert snapshot.cut_rect == recut != old.cut_rect  # the bbox grown, as refined
    assert_agree(panel, sid)

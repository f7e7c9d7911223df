"""A cut corrected by hand is locked (``Snapshot.by_hand``, saved in the project): neither
a new animal's Accept nor "Cut all boxes" takes pixels back from it, before or after the
project is saved and opened again."""

from __future__ import annotations

from factories.shell_helpers import drag, line
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest

from herdstudio.commands.cut import herd_of
from herdstudio.core.project.disk.io import load_project, save_project
from herdstudio.gui.cut.herd import free_indices


def cut_rect(qtbot, panel, rect) -> None:
    x, y, w, h = rect
    panel.set_tool("rect")
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((x, y), (x + w, y + h)))


def test_a_cut_touched_up_with_the_brush_is_locked_and_stays_so_after_saving(qtbot, pair, tmp_path):
    from factories.herd_synth import CALF_RECT, LEFT_RECT

    panel, truth = pair
    cut_rect(qtbot, panel, LEFT_RECT)  # the cow's cut takes the calf too
    panel.set_tool("brush")
    drag(panel.canvas, line((70.5, 80.5), (100.5, 80.5)))  # a touch-up inside the cow
    QTest.keyClick(panel.canvas, Qt.Key.Key_Return)
    project = panel.session.project
    cow_id = panel.snapshots.selected_ids()[0]
    cow = project.snapshots[cow_id]
    assert cow.by_hand and cow.cut_rect is not None
    assert "Corrected by hand: locked" in panel.status.text()
    assert free_indices(project, "side", None) == []

    cut_rect(qtbot, panel, CALF_RECT)  # the locked cow keeps the calf: said, nothing lost
    assert panel.controller.draft is not None and not panel.controller.draft.has_mask
    assert f"its pixels belong to {cow_id}, locked" in panel.status.text()
    assert panel.session.project.snapshots[cow_id] is cow
    panel.controller.discard()

    cx, cy, cw, ch = CALF_RECT  # "Cut all boxes" over the calf: the cow gives nothing back
    panel.controller.proposals = [(cx + 4, cy + 4, cw - 8, ch - 8)]
    panel.controller.proposals_changed.emit()
    with qtbot.waitSignal(panel.runner.finished, timeout=20000):
        panel.actions_by_name["cut_all"].trigger()
    qtbot.waitUntil(lambda: "cut together" in panel.status.text(), timeout=5000)
    assert panel.session.project.snapshots[cow_id] is cow
    assert "gave back" not in panel.status.text()
    assert f"{cow_id} locked (corrected by hand" in panel.status.text()

    folder = tmp_path / "proj"
    save_project(panel.session.project, folder)
    loaded = load_project(folder)
    assert loaded.snapshots[cow_id].by_hand
    members, free = herd_of(loaded, "side")
    assert len(members) == len(loaded.snapshots) and cow_id not in [
        s.id for i, s in enumerate(loaded.snapshots_of("side")) if i in free
    ]


def test_a_cut_accepted_without_hand_edits_stays_unlocked(qtbot, pair):
    from factories.herd_synth import LEFT_RECT

    panel, _ = pair
    cut_rect(qtbot, panel, LEFT_RECT)
    QTest.keyClick(panel.canvas, Qt.Key.Key_Return)
    cow = panel.session.project.snapshots[panel.snapshots.selected_ids()[0]]
    assert not cow.by_hand
    assert "Corrected by hand" not in panel.status.text()
    assert free_indices(panel.session.project, "side", None) == [0]

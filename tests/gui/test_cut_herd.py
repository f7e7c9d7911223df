"""The cut panel with a herd: selection after Accept, careful Delete, status messages,
cached overlays in each cut-out's colour, herd-aware cuts and proposals, driven as a
user drives them."""

from __future__ import annotations

import numpy as np
import pytest
from factories.cut_photos import disc_photo, leg_photo
from factories.herd_synth import CALF_RECT, LEFT_RECT, herd_photo, in_photo
from factories.shell_helpers import (
    click,
    drag,
    line,
    one_view_project,
    shown_cut_panel,
    write_photo,
)
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QMessageBox

from herdstudio.core.pose.render import iou
from herdstudio.gui.cut.panel import CutPanel
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner


def cut_and_accept(qtbot, panel, rect) -> str:
    x, y, w, h = rect
    panel.set_tool("rect")
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((x, y), (x + w, y + h)))
    QTest.keyClick(panel.canvas, Qt.Key.Key_Return)
    return panel.snapshots.selected_ids()[0]


def test_after_accept_only_the_new_snapshot_is_selected_everywhere(qtbot, herd):
    panel, animals = herd
    first = cut_and_accept(qtbot, panel, animals[0][0])
    panel.snapshots.list.selectAll()
    second = cut_and_accept(qtbot, panel, animals[1][0])
    assert panel.snapshots.selected_ids() == [second]
    assert panel.selected_ids == {second}  # the photo outlines the same one
    frames = {sid: panel.overlays.snapshot_items(sid).frame for sid in (first, second)}
    assert frames[second].pen().style() != Qt.PenStyle.NoPen
    assert frames[first].pen().style() == Qt.PenStyle.NoPen
    assert f"Snapshot {second} added" in panel.status.text()  # issue 22: not "saved" (Untitled)
    # every cut-out in its own colour, its name at its box
    labels = {sid: panel.overlays.snapshot_items(sid).label for sid in (first, second)}
    assert labels[first].text() == first and labels[second].text() == second
    assert labels[first].brush().color() != labels[second].brush().color()
    # herd-aware: the second cut took none of the first's pixels
    project = panel.session.project
    a, b = project.snapshots[first], project.snapshots[second]
    canvas = np.zeros((200, 400), bool)
    canvas[a.bbox[1] : a.bbox[1] + a.bbox[3], a.bbox[0] : a.bbox[0] + a.bbox[2]] = a.mask
    assert not canvas[b.bbox[1] : b.bbox[1] + b.bbox[3], b.bbox[0] : b.bbox[0] + b.bbox[2]][
        b.mask
    ].any()


def test_delete_of_several_asks_first_and_the_status_follows(qtbot, herd, monkeypatch):
    panel, animals = herd
    ids = [cut_and_accept(qtbot, panel, animals[i][0]) for i in range(2)]
    asked = []

    def answer(*args, **kwargs):
        asked.append(args[2])
        return (
            QMessageBox.StandardButton.Cancel
            if len(asked) == 1
            else (QMessageBox.StandardButton.Yes)
        )

    monkeypatch.setattr(QMessageBox, "question", answer)
    panel.snapshots.list.selectAll()
    panel.snapshots.list.setFocus()
    QTest.keyClick(panel.snapshots.list, Qt.Key.Key_Delete)
    assert asked == ["Delete 2 snapshots? (Ctrl+Z brings them back.)"]
    assert len(panel.session.project.snapshots) == 2  # cancelled: nothing deleted
    QTest.keyClick(panel.snapshots.list, Qt.Key.Key_Delete)
    assert not panel.session.project.snapshots
    assert panel.status.text().startswith(f"Deleted {ids[0]}, {ids[1]}")
    panel.session.undo_stack.undo()
    assert len(panel.session.project.snapshots) == 2
    assert panel.status.text().startswith("Undone: Delete 2 snapshots")
    panel.snapshots.select(ids[0])
    QTest.keyClick(panel.snapshots.list, Qt.Key.Key_Delete)  # one: no question
    assert len(asked) == 2 and list(panel.session.project.snapshots) == [ids[1]]


def test_overlays_are_rendered_once_per_snapshot_and_dimmed_during_a_cut(qtbot, herd):
    panel, animals = herd
    first = cut_and_accept(qtbot, panel, animals[0][0])
    renders = panel.overlays.renders
    cut_and_accept(qtbot, panel, animals[1][0])
    assert panel.overlays.renders == renders + 1  # only the new one was drawn
    panel.snapshots.select(first)
    assert panel.overlays.renders == renders + 1  # selecting redraws nothing
    x, y, w, h = animals[2][0]
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((x, y), (x + w, y + h)))
    assert panel.overlays.snapshot_items(first).tint.opacity() < 0.5  # others dimmed
    QTest.keyClick(panel.canvas, Qt.Key.Key_Escape)
    assert panel.overlays.snapshot_items(first).tint.opacity() == 1.0


def test_proposals_appear_a_click_cuts_one_and_delete_dismisses(qtbot, herd):
    panel, animals = herd
    cut_and_accept(qtbot, panel, animals[0][0])
    with qtbot.waitSignal(panel.controller.proposals_changed, timeout=10000):
        QTest.keyClick(panel.canvas, Qt.Key.Key_S)
    boxes = list(panel.controller.proposals)
    assert len(boxes) >= 2 and len(panel.overlays.proposal_items) == len(boxes)
    assert all(item.pen().style() == Qt.PenStyle.DashLine for item in panel.overlays.proposal_items)
    QTest.keyClick(panel.canvas, Qt.Key.Key_Tab)
    assert panel.focused_proposal == 1
    QTest.keyClick(panel.canvas, Qt.Key.Key_Delete)
    assert len(panel.controller.proposals) == len(boxes) - 1
    assert boxes[1] not in panel.controller.proposals
    x, y, w, h = panel.controller.proposals[0]
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        click(panel.canvas, x + w / 2, y + h / 2)
    draft = panel.controller.draft
    assert draft is not None and draft.has_mask
    QTest.keyClick(panel.canvas, Qt.Key.Key_Return)
    assert len(panel.session.project.snapshots) == 2


def test_herd_toggle_switches_the_exclusion_off(qtbot, herd):
    panel, animals = herd
    cut_and_accept(qtbot, panel, animals[0][0])
    panel.actions_by_name["herd"].trigger()
    assert not panel.controller.herd_aware and "off" in panel.status.text()


def test_edit_again_refines_from_the_snapshot_mask_and_flags_show(qtbot, herd):
    panel, animals = herd
    first = cut_and_accept(qtbot, panel, animals[0][0])
    snapshot = panel.session.project.snapshots[first]
    panel.snapshots.list.setFocus()
    QTest.keyClick(panel.snapshots.list, Qt.Key.Key_Return)  # edit again
    draft = panel.controller.draft
    assert draft.snapshot_id == first and draft.mask is snapshot.mask
    panel.canvas.setFocus()
    QTest.keyClick(panel, Qt.Key.Key_3)
    x, y, w, h = snapshot.bbox
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((x + w / 2, y + h / 2), (x + w / 2 + 2, y + h / 2)))
    again = panel.controller.draft.mask
    assert abs(int(again.sum()) - int(snapshot.mask.sum())) < 0.25 * snapshot.mask.sum()
    QTest.keyClick(panel.canvas, Qt.Key.Key_Return)
    assert list(panel.session.project.snapshots) == [first]  # saved back, no new snapshot
    # a cut touching the border gets a badge in the list
    edge = (0, 0, 60, 60)
    cut_and_accept(qtbot, panel, edge)
    item = panel.snapshots.list.item(1)
    assert "⚠" in item.text() and "border" in item.text()


def test_a_rectangle_dragged_from_inside_a_proposal_stays_a_rectangle(qtbot, herd):
    panel, animals = herd
    cut_and_accept(qtbot, panel, animals[0][0])
    panel.controller.proposals = [(100, 10, 150, 140)]
    panel.controller.proposals_changed.emit()
    x, y, w, h = animals[2][0]
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((x, y), (x + w, y + h)))
    assert panel.controller.draft.rect == pytest.approx((x, y, w, h), abs=2)
    assert panel.controller.proposals == [(100, 10, 150, 140)]  # not taken as a click


def test_cli_cut_into_a_project_equals_the_panels_accept(qtbot, tmp_path):
    import shutil

    from herdstudio.cli import main
    from herdstudio.core.project.disk.io import load_project

    image, animals = herd_photo(np.random.default_rng(6), count=3)
    photo = write_photo(tmp_path / "herd.png", image)
    cli = tmp_path / "cli.herd"
    assert main(["new", str(photo), "--out", str(cli)]) == 0
    first = ",".join(map(str, animals[0][0]))
    assert main(["cut", "--project", str(cli), "--rect", first]) == 0
    gui = tmp_path / "gui.herd"
    shutil.copytree(cli, gui)
    second = animals[1][0]
    assert main(["cut", "--project", str(cli), "--rect", ",".join(map(str, second))]) == 0
    session = Session(load_project(gui))
    runner = JobRunner()
    panel = CutPanel(session, runner)
    qtbot.addWidget(panel)
    with qtbot.waitSignal(panel.image_loaded, timeout=5000):
        panel.show()
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        panel.controller.start_rect("side", second)
    sid = panel.accept()
    runner.wait(5000)
    by_cli = load_project(cli).snapshots["s02"]
    by_gui = session.project.snapshots[sid]
    assert sid == "s02" and by_gui.bbox == by_cli.bbox
    assert np.array_equal(by_gui.mask, by_cli.mask)


def test_a_rectangle_an_earlier_cut_took_is_cut_and_accept_takes_its_pixels_back(qtbot, pair):
    panel, truth = pair
    cow_id = cut_and_accept(qtbot, panel, LEFT_RECT)
    project = panel.session.project
    before = project.snapshots[cow_id]
    assert iou(in_photo(before, truth.shape), truth > 0) > 0.95  # it took the calf
    x, y, w, h = CALF_RECT
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((x, y), (x + w, y + h)))
    assert "takes its pixels back" in panel.status.text()
    QTest.keyClick(panel.canvas, Qt.Key.Key_Return)
    project = panel.session.project
    calf_id = panel.snapshots.selected_ids()[0]
    cow = in_photo(project.snapshots[cow_id], truth.shape)
    calf = in_photo(project.snapshots[calf_id], truth.shape)
    assert iou(calf, truth == 2) > 0.9 and iou(cow, truth == 1) > 0.9
    assert not (cow & calf).any()
    assert f"Taken back from {cow_id}" in panel.status.text()
    panel.session.undo_stack.undo()  # one step: the calf goes, the cow is whole again
    assert calf_id not in panel.session.project.snapshots
    assert panel.session.project.snapshots[cow_id] is before


def test_cut_all_boxes_cuts_the_rectangle_and_the_proposals_together_as_one_step(qtbot, pair):
    panel, truth = pair
    x, y, w, h = LEFT_RECT
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((x, y), (x + w, y + h)))
    cx, cy, cw, ch = CALF_RECT  # as Find similar would propose it (grown 5% when cut)
    panel.controller.proposals = [(cx + 4, cy + 4, cw - 8, ch - 8)]
    panel.controller.proposals_changed.emit()
    steps = panel.session.undo_stack.count()
    with qtbot.waitSignal(panel.runner.finished, timeout=20000):
        panel.actions_by_name["cut_all"].trigger()
    qtbot.waitUntil(lambda: len(panel.session.project.snapshots) == 2, timeout=5000)
    masks = [in_photo(s, truth.shape) for s in panel.session.project.snapshots.values()]
    cow, calf = sorted(masks, key=lambda m: np.nonzero(m)[1].mean())
    assert iou(cow, truth == 1) > 0.9 and iou(calf, truth == 2) > 0.9
    assert not (cow & calf).any() and panel.controller.draft is None
    assert "2 animal(s) cut together" in panel.status.text()
    assert panel.session.undo_stack.count() == steps + 1
    panel.session.undo_stack.undo()
    assert not panel.session.project.snapshots


def _panel_on(qtbot, tmp_path, image):
    photo = write_photo(tmp_path / "photo.png", image)
    return shown_cut_panel(qtbot, Session(one_view_project(photo)))


def test_the_lasso_tool_follows_the_edge_between_clicks(qtbot, tmp_path):
    image, truth = disc_photo()
    panel, runner = _panel_on(qtbot, tmp_path, image)
    panel.set_tool("lasso")
    angles = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    for a in angles:
        click(panel.canvas, 80.5 + 41 * np.cos(a), 70.5 + 41 * np.sin(a))
    click(panel.canvas, 80.5 + 41, 70.5)  # on the first point: closes it
    qtbot.waitUntil(lambda: panel.controller.draft is not None, timeout=10000)
    draft = panel.controller.draft
    mask = np.zeros(truth.shape, bool)
    x, y, w, h = draft.bbox
    mask[y : y + h, x : x + w] = draft.mask
    assert iou(mask, truth) > 0.95
    runner.wait(5000)


def test_a_snapped_brush_stroke_along_a_leg_claims_the_leg(qtbot, tmp_path):
    image, leg = leg_photo()
    panel, runner = _panel_on(qtbot, tmp_path, image)
    panel.actions_by_name["snap"].trigger()
    assert panel.controller.snap
    panel.size_box.setValue(2)
    panel.set_tool("brush")
    drag(panel.canvas, line((60.5, 62.5), (60.5, 108.5)))
    draft = panel.controller.draft
    mask = np.zeros(leg.shape, bool)
    x, y, w, h = draft.bbox
    mask[y : y + h, x : x + w] = draft.mask
    part = leg.copy()
    part[:62], part[110:] = False, False
    assert (mask & part).sum() > 0.85 * part.sum() and (mask & ~leg).sum() < 0.1 * leg.sum()
    runner.wait(5000)


def test_cut_all_boxes_is_dropped_when_the_view_changed_meanwhile(qtbot, pair):
    panel, truth = pair
    cow_id = cut_and_accept(qtbot, panel, LEFT_RECT)
    panel.controller.proposals = [CALF_RECT]
    said = []
    panel.controller.message.connect(said.append)
    panel.actions_by_name["cut_all"].trigger()
    panel.session.undo_stack.undo()  # the accept undone while the cut runs
    qtbot.waitUntil(lambda: any("changed while cutting" in m for m in said), timeout=20000)
    assert cow_id not in panel.session.project.snapshots
    assert not panel.session.project.snapshots

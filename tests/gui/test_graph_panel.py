import math

import pytest
from factories.shell_helpers import shown
from factories.synthetic_projects import ellipse_project
from PySide6.QtCore import QPoint, Qt
from PySide6.QtTest import QTest

from herdstudio.core.order import ordering
from herdstudio.gui.panels.graph_panel import GraphPanel
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner


def _drag(widget, start: QPoint, end: QPoint, steps: int = 6) -> None:
    QTest.mousePress(widget, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, start)
    for k in range(1, steps + 1):
        QTest.mouseMove(widget, start + (end - start) * (k / steps))
    QTest.mouseRelease(widget, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, end)


def _item_center(strip, row: int) -> QPoint:
    return strip.visualItemRect(strip.item(row)).center()


@pytest.fixture
def ordered(qtbot, tmp_path):
    session = Session(ellipse_project(tmp_path / "proj", 8))
    runner = JobRunner()
    panel = shown(qtbot, GraphPanel(session, runner), (1300, 850))
    with qtbot.waitSignal(runner.finished, timeout=30000):
        qtbot.mouseClick(panel.recompute_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: panel.graph.is_drawn, timeout=10000)  # nodes come a turn later
    yield session, runner, panel
    runner.wait(30000)  # no job may outlive the test's widgets


@pytest.mark.slow
def test_recompute_draws_the_cycle(ordered):
    session, _runner, panel = ordered
    cycle = session.project.cycles["side"]
    assert len(cycle.order) >= 6
    assert "side" in session.project.distances
    closed = 1 if cycle.kind == "full" else 0
    assert len(panel.graph.path_points) == len(cycle.order) + closed
    assert set(panel.graph.node_items) == set(session.project.distances["side"].snapshot_ids)
    assert panel.strip.ids() == cycle.order
    assert f"{cycle.cost:.4f}" in panel.cost_label.text()
    assert session.undo_stack.count() == 1


@pytest.mark.slow
def test_dragging_a_thumbnail_reorders_and_undo_reverts(qtbot, ordered):
    session, runner, panel = ordered
    before = session.project.cycles["side"]
    strip = panel.strip
    start, end = _item_center(strip, 0), _item_center(strip, 2) + QPoint(20, 0)
    _drag(strip.viewport(), start, end)
    expected = (*before.order[1:3], before.order[0], *before.order[3:])
    assert not runner.is_running()  # scored exactly at once, no optimizer round trip
    cycle = session.project.cycles["side"]
    assert cycle.order == expected and cycle.cost > before.cost  # the optimum was better
    assert set(cycle.terms) == {"Cs", "Cu", "Cd"}
    assert cycle.inputs == ordering.cycle_inputs(session.project, "side")
    assert session.project.constraints["side"].pinned == expected
    assert strip.ids() == expected
    assert session.undo_stack.count() == 2
    assert session.undo_stack.undoText() == "Reorder the cycle"
    session.undo_stack.undo()
    assert session.project.cycles["side"] is before
    assert "side" not in session.project.constraints
    assert strip.ids() == before.order


@pytest.mark.slow
def test_a_pinned_order_survives_a_recompute(qtbot, ordered):
    session, runner, panel = ordered
    strip = panel.strip
    _drag(strip.viewport(), _item_center(strip, 3), _item_center(strip, 0) - QPoint(20, 0))
    pinned = session.project.constraints["side"].pinned
    with qtbot.waitSignal(runner.finished, timeout=30000):
        qtbot.mouseClick(panel.recompute_button, Qt.MouseButton.LeftButton)
    order = session.project.cycles["side"].order
    assert [s for s in order if s in pinned] == list(pinned)
    qtbot.mouseClick(panel.unpin_button, Qt.MouseButton.LeftButton)
    assert "side" not in session.project.constraints


@pytest.mark.slow
def test_drag_out_leaves_a_snapshot_out_and_back_in(qtbot, ordered):
    session, _runner, panel = ordered
    strip, shelf = panel.strip, panel.shelf
    gone = strip.ids()[1]
    target = shelf.viewport().mapToGlobal(shelf.viewport().rect().center())
    _drag(strip.viewport(), _item_center(strip, 1), strip.viewport().mapFromGlobal(target))
    assert gone not in session.project.cycles["side"].order
    assert session.project.snapshots[gone].excluded
    assert gone in shelf.ids()
    row = shelf.ids().index(gone)
    drop = strip.viewport().mapToGlobal(_item_center(strip, 0) - QPoint(30, 0))
    _drag(shelf.viewport(), _item_center(shelf, row), shelf.viewport().mapFromGlobal(drop))
    assert session.project.cycles["side"].order[0] == gone
    assert not session.project.snapshots[gone].excluded
    session.undo_stack.undo()
    session.undo_stack.undo()
    assert not session.project.snapshots[gone].excluded
    assert gone in session.project.cycles["side"].order


@pytest.mark.slow
def test_parameters_are_undoable_edits_and_mark_the_cycle_stale(qtbot, ordered):
    session, _runner, panel = ordered
    box = panel.form.lambda1
    box.setFocus()
    qtbot.keyClick(box, Qt.Key.Key_Up)
    qtbot.keyClick(box, Qt.Key.Key_Up)
    assert session.project.parameters.lambda1 == pytest.approx(2.7)
    assert session.undo_stack.count() == 2  # two arrow presses merge into one step
    assert "Out of date" in panel.status.text()
    panel.form.cycle.setCurrentIndex(panel.form.cycle.findData("full"))
    assert session.project.parameters.cycle == "full"
    session.undo_stack.undo()
    session.undo_stack.undo()
    assert session.project.parameters.lambda1 == 2.5 and box.value() == 2.5
    assert panel.status.text() == ""


def test_the_gallop_example_shows_its_twelve_frame_cycle(qtbot):
    from pathlib import Path

    from herdstudio.core.project.disk.io import load_project

    folder = Path(__file__).resolve().parents[2] / "examples" / "muybridge-gallop"
    if not (folder / "project.json").is_file():
        pytest.skip("examples/muybridge-gallop is not there")
    session = Session(load_project(folder))
    panel = GraphPanel(session, JobRunner())
    qtbot.addWidget(panel)
    qtbot.waitUntil(lambda: panel.graph.is_drawn, timeout=10000)
    cycle = session.project.cycles["side"]
    assert len(panel.graph.node_items) == len(session.project.distances["side"].snapshot_ids)
    assert len(panel.graph.path_points) == len(cycle.order) + (cycle.kind == "full")
    assert panel.strip.ids() == cycle.order
    assert all(not panel.thumbnails.get(session.project, s).isNull() for s in cycle.order)


@pytest.mark.slow
def test_ordering_a_half_mirrored_herd_flips_it_to_one_heading_undoably(qtbot, tmp_path):
    import dataclasses

    from factories.synthetic_projects import horse_project

    from herdstudio.core.pose import heading

    project = horse_project(tmp_path / "horses", 4)
    mirrored = project.snapshots["h02"]
    project.snapshots["h02"] = dataclasses.replace(mirrored, mask=mirrored.mask[:, ::-1].copy())
    session = Session(project)
    runner = JobRunner()
    panel = GraphPanel(session, runner)
    qtbot.addWidget(panel)
    panel.show()
    with qtbot.waitSignal(runner.finished, timeout=60000):
        qtbot.mouseClick(panel.recompute_button, Qt.MouseButton.LeftButton)
    runner.wait(30000)
    estimate = session.project.headings["side"]
    assert estimate.facing == "right" and estimate.snapshots["h02"] == "left"
    assert session.project.snapshots["h02"].flipped  # flipped to face the herd
    assert not any(session.project.snapshots[s].flipped for s in ("h01", "h03", "h04"))
    assert heading.snapshot_heading(session.project, "h02") == "left (flipped)"
    session.undo_stack.undo()  # one step: the ordering and the flip it made
    assert not session.project.snapshots["h02"].flipped


def test_gallop_graph_nodes_do_not_overlap(qtbot):
    from pathlib import Path

    from herdstudio.core.project.disk.io import load_project

    folder = Path(__file__).resolve().parents[2] / "examples" / "muybridge-gallop"
    if not (folder / "project.json").is_file():
        pytest.skip("examples/muybridge-gallop is not there")
    session = Session(load_project(folder))
    panel = GraphPanel(session, JobRunner())
    qtbot.addWidget(panel)
    panel.resize(900, 600)  # a small window: nodes were 26 px apart (56 px thumbnails)
    panel.show()
    qtbot.waitExposed(panel)
    view = panel.graph
    qtbot.waitUntil(lambda: view.is_drawn and bool(view.node_items), timeout=10000)
    centres = {sid: view.mapFromScene(view.node_scene_pos(sid)) for sid in view.node_items}
    ids = sorted(centres)
    gaps = [
        math.hypot((centres[a] - centres[b]).x(), (centres[a] - centres[b]).y())
        for i, a in enumerate(ids)
        for b in ids[i + 1 :]
    ]
    assert min(gaps) >= view.node_size, min(gaps)
    panel.resize(1300, 850)  # and bigger again: still apart
    qtbot.wait(10)
    qtbot.waitUntil(lambda: view.is_drawn and bool(view.node_items), timeout=10000)
    centres = {sid: view.mapFromScene(view.node_scene_pos(sid)) for sid in view.node_items}
    a, b = centres["f01"], centres["f02"]
    assert math.hypot((a - b).x(), (a - b).y()) >= view.node_size


@pytest.mark.slow
def test_bringing_in_a_snapshot_without_distances_saves_stale_then_scores(qtbot, tmp_path):
    import dataclasses

    from herdstudio.core.project.disk.io import load_project, save_project

    project = ellipse_project(tmp_path / "proj", 7)
    late = list(project.snapshots)[2]
    project.snapshots[late] = dataclasses.replace(project.snapshots[late], excluded=True)
    session, runner = Session(project), JobRunner()
    panel = shown(qtbot, GraphPanel(session, runner), (1300, 850))
    with qtbot.waitSignal(runner.finished, timeout=30000):
        qtbot.mouseClick(panel.recompute_button, Qt.MouseButton.LeftButton)
    assert late in panel.shelf.ids() and late not in session.project.distances["side"].snapshot_ids
    steps = session.undo_stack.count()
    row = panel.shelf.ids().index(late)
    drop = panel.strip.viewport().mapToGlobal(_item_center(panel.strip, 1) - QPoint(30, 0))
    shelf = panel.shelf.viewport()
    with qtbot.waitSignal(runner.finished, timeout=30000):
        _drag(shelf, _item_center(panel.shelf, row), shelf.mapFromGlobal(drop))
        interim = session.project.cycles["side"]
        assert interim.order[1] == late and "Scoring the new order" in panel.cost_label.text()
        save_project(session.project, tmp_path / "proj")  # a stale cycle saves as stale
        assert load_project(tmp_path / "proj").cycles["side"].order == interim.order
    cycle = session.project.cycles["side"]
    assert cycle.order == interim.order and cycle.inputs == ordering.cycle_inputs(
        session.project, "side"
    )
    assert f"{cycle.cost:.4f}" in panel.cost_label.text()
    assert session.undo_stack.count() == steps + 1  # the scoring merged into the hand edit

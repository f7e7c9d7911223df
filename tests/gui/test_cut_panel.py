import threading
import time

import numpy as np
import pytest
from factories.herd_synth import in_photo
from factories.shell_helpers import (
    animal_rect,
    click,
    drag,
    herd_photo,
    line,
    one_view_project,
    shown_cut_panel,
    write_photo,
)
from PySide6.QtCore import Qt, QTimer
from PySide6.QtTest import QTest

from herdstudio.core.cut import segmentation as seg
from herdstudio.core.errors import Cancelled
from herdstudio.gui.cut import controller as controller_module
from herdstudio.gui.cut.panel import CutPanel
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner


@pytest.fixture
def panel(qtbot, tmp_path):
    photo = write_photo(tmp_path / "herd.png")
    session = Session(one_view_project(photo))
    panel, runner = shown_cut_panel(qtbot, session, (900, 600))
    yield panel
    runner.wait(5000)


def cut_rectangle(qtbot, panel, rect=None):
    x, y, w, h = rect or animal_rect()
    panel.set_tool("rect")
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((x, y), (x + w, y + h)))
    return panel.controller.draft


def full_mask(draft, shape=(220, 320)):
    return in_photo(draft, shape)


def test_rectangle_drag_shows_a_proposal_on_the_animal(qtbot, panel):
    draft = cut_rectangle(qtbot, panel)
    mask = full_mask(draft)
    assert draft.rect == pytest.approx(animal_rect(), abs=2)
    assert mask[110, 96]  # the animal's centre
    assert not mask[10, 10] and mask.sum() > 1500
    assert panel.canvas.layer("proposal").isVisible()
    assert panel.session.undo_stack.count() == 1


def test_strokes_refine_and_undo_redo_restore_each_state(qtbot, panel):
    first = cut_rectangle(qtbot, panel)
    QTest.keyClick(panel, Qt.Key.Key_0)
    assert panel.tool_name == "bg"
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((80, 110), (110, 110)))
    second = panel.controller.draft
    assert len(second.strokes) == 1 and second.strokes[0][1].label == "bg"
    assert not full_mask(second)[110, 95]  # sure background wins
    stack = panel.session.undo_stack
    assert stack.count() == 2  # the stroke and its proposal are one step
    stack.undo()
    assert panel.controller.draft is first
    stack.undo()
    assert panel.controller.draft is None
    assert not panel.canvas.layer("proposal").isVisible()
    stack.redo()
    assert panel.controller.draft is first
    stack.redo()
    assert panel.controller.draft is second


def test_accept_adds_a_snapshot_and_undo_brings_the_draft_back(qtbot, panel):
    draft = cut_rectangle(qtbot, panel)
    QTest.keyClick(panel.canvas, Qt.Key.Key_Return)
    project = panel.session.project
    assert len(project.snapshots) == 1
    snapshot = next(iter(project.snapshots.values()))
    assert snapshot.view == "side" and snapshot.mask.any()
    assert snapshot.mask.sum() == full_mask(draft).sum()
    assert panel.controller.draft is None
    assert panel.snapshots.selected_ids() == [snapshot.id]
    panel.session.undo_stack.undo()
    assert not project.snapshots and panel.controller.draft is draft


def test_undo_and_redo_actions_walk_a_stroke_and_its_proposal_as_one_step(qtbot, panel):
    stack = panel.session.undo_stack
    undo, redo = stack.createUndoAction(panel), stack.createRedoAction(panel)
    first = cut_rectangle(qtbot, panel)
    QTest.keyClick(panel, Qt.Key.Key_1)
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((90, 100), (100, 120)))
    second = panel.controller.draft
    assert not second.pending and second.strokes[-1][1].label == "fg"
    assert stack.count() == 2 and undo.text() == "Undo Stroke: fg"
    undo.trigger()
    assert panel.controller.draft is first and not first.pending
    assert panel.actions_by_name["accept"].isEnabled()  # the panel shows the draft it has
    redo.trigger()
    assert panel.controller.draft is second
    assert np.array_equal(full_mask(panel.controller.draft), full_mask(second))


def test_a_proposal_arriving_after_its_stroke_was_undone_is_dropped(qtbot, panel, monkeypatch):
    first = cut_rectangle(qtbot, panel)
    release, real = threading.Event(), controller_module.herd_cut

    def held(*args, **kwargs):
        release.wait(60)  # bounded: a failing test never hangs
        return real(*args, **kwargs)

    monkeypatch.setattr(controller_module, "herd_cut", held)
    QTest.keyClick(panel, Qt.Key.Key_0)
    drag(panel.canvas, line((80, 110), (110, 110)))
    assert panel.controller.draft.pending
    stack = panel.session.undo_stack
    stack.undo()
    assert panel.controller.draft is first
    with qtbot.waitSignal(panel.runner.finished, timeout=10000):
        release.set()
    assert panel.controller.draft is first  # the late proposal changed nothing
    assert (stack.count(), stack.index()) == (2, 1)


def test_accept_is_one_step_and_redo_accepts_again(qtbot, panel):
    draft = cut_rectangle(qtbot, panel)
    stack, project = panel.session.undo_stack, panel.session.project
    QTest.keyClick(panel.canvas, Qt.Key.Key_Return)
    (sid,) = project.snapshots
    accepted = project.snapshots[sid]
    assert stack.count() == 2 and stack.undoText() == "Accept cut"
    stack.undo()
    assert not project.snapshots and panel.controller.draft is draft
    assert panel.snapshots.list.count() == 0 and panel.overlays.snapshot_items(sid) is None
    stack.redo()
    assert project.snapshots == {sid: accepted} and panel.controller.draft is None
    assert panel.snapshots.list.count() == 1
    stack.undo()
    stack.undo()
    assert panel.controller.draft is None and not project.snapshots


def test_brush_and_eraser_strokes_are_one_undo_step_each(qtbot, panel):
    stack = panel.session.undo_stack
    QTest.keyClick(panel, Qt.Key.Key_B)
    panel.size_box.setValue(6)
    drag(panel.canvas, line((40, 40), (120, 40)))
    assert stack.count() == 1
    painted = full_mask(panel.controller.draft)
    assert painted[40, 80] and painted[40, 40] and not painted[60, 80]
    QTest.keyClick(panel, Qt.Key.Key_E)
    drag(panel.canvas, line((80, 30), (80, 50)))
    assert stack.count() == 2
    erased = full_mask(panel.controller.draft)
    assert not erased[40, 80] and erased[40, 50]
    stack.undo()
    assert np.array_equal(full_mask(panel.controller.draft), painted)
    stack.undo()
    assert panel.controller.draft is None


def test_brush_edits_survive_a_grabcut_refine(qtbot, panel):
    cut_rectangle(qtbot, panel)
    QTest.keyClick(panel, Qt.Key.Key_B)
    panel.size_box.setValue(4)
    drag(panel.canvas, line((150, 20), (170, 20)))  # far outside the animal
    QTest.keyClick(panel, Qt.Key.Key_1)
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((90, 100), (100, 100)))
    assert full_mask(panel.controller.draft)[20, 160]


def test_polygon_adds_and_cuts_away(qtbot, panel):
    QTest.keyClick(panel, Qt.Key.Key_P)
    for x, y in ((200, 40), (260, 40), (260, 100), (200, 100)):
        click(panel.canvas, x, y)
    click(panel.canvas, 200, 40)  # near the first vertex: closes
    mask = full_mask(panel.controller.draft)
    assert mask[70, 230] and not mask[120, 230]
    drag(
        panel.canvas,
        [(220, 60), (240, 60), (240, 80), (220, 80)],
        button=Qt.MouseButton.RightButton,
    )
    mask = full_mask(panel.controller.draft)
    assert not mask[70, 230] and mask[50, 205]
    assert panel.session.undo_stack.count() == 2


def test_snapshot_list_verbs_are_undoable(qtbot, panel, monkeypatch):
    cut_rectangle(qtbot, panel)
    sid = panel.accept()
    listing = panel.snapshots
    assert listing.list.count() == 1
    monkeypatch.setattr(
        "herdstudio.gui.snapshot_list.QInputDialog.getText", lambda *a, **k: ("lead mare", True)
    )
    listing.actions_by_name["rename"].trigger()
    listing.actions_by_name["flip"].trigger()
    listing.actions_by_name["exclude"].trigger()
    snapshot = panel.session.project.snapshots[sid]
    assert (snapshot.name, snapshot.flipped, snapshot.excluded) == ("lead mare", True, True)
    assert "lead mare" in listing.list.item(0).text()
    listing.actions_by_name["edit"].trigger()
    assert panel.controller.draft.snapshot_id == sid
    listing.actions_by_name["delete"].trigger()
    assert sid not in panel.session.project.snapshots and listing.list.count() == 0
    for _ in range(5):
        panel.session.undo_stack.undo()
    assert panel.session.project.snapshots[sid].name == ""


def test_edit_again_updates_the_same_snapshot(qtbot, panel):
    cut_rectangle(qtbot, panel)
    sid = panel.accept()
    before = panel.session.project.snapshots[sid]
    panel.controller.edit_again(sid)
    QTest.keyClick(panel, Qt.Key.Key_B)
    panel.size_box.setValue(5)
    drag(panel.canvas, line((150, 30), (160, 30)))
    panel.accept()
    after = panel.session.project.snapshots[sid]
    assert list(panel.session.project.snapshots) == [sid]
    assert after.mask.sum() > before.mask.sum() and after.bbox != before.bbox


@pytest.mark.slow
def test_grabcut_on_a_large_photo_runs_off_the_gui_thread(qtbot, tmp_path, monkeypatch, request):
    big = np.kron(herd_photo(), np.ones((20, 20, 1), np.uint8))  # 6400 x 4400 = 28 MP
    photo = tmp_path / "big.jpg"
    write_photo(photo, big)
    threads, outcomes = [], []
    real = seg.grabcut

    def spy(*args, **kwargs):  # the real GrabCut, noting its thread and how it ended
        threads.append(threading.get_ident())
        try:
            result = real(*args, **kwargs)
        except Cancelled:
            outcomes.append("cancelled")
            raise
        outcomes.append("done")
        return result

    monkeypatch.setattr(seg, "grabcut", spy)
    runner = JobRunner()
    panel = CutPanel(Session(one_view_project(photo)), runner)
    qtbot.addWidget(panel)
    request.addfinalizer(lambda: runner.wait(30000))
    with qtbot.waitSignal(panel.image_loaded, timeout=20000):
        panel.show()
    ticks = []
    timer = QTimer()
    timer.timeout.connect(lambda: ticks.append(time.monotonic()))
    timer.start(5)
    rect = tuple(v * 20 for v in animal_rect())
    started = time.monotonic()
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=30000):
        panel.controller.start_rect("side", rect)
        assert panel.runner.is_running("grabcut")
    assert outcomes == ["done"] and threads[0] != threading.get_ident()
    assert len([t for t in ticks if t > started]) >= 3  # the event loop kept serving
    draft = panel.controller.draft
    assert draft.has_mask and full_mask(draft, big.shape[:2])[110 * 20, 96 * 20]

    def stop_at_first_progress(name, done, total):  # the user presses Stop mid-run
        if name == "grabcut" and panel.actions_by_name["cancel"].isEnabled():
            panel.actions_by_name["cancel"].trigger()

    qtbot.waitUntil(lambda: not runner.is_running(), timeout=5000)  # the first job's signals
    runner.progress.connect(stop_at_first_progress)
    cancelled_at = time.monotonic()
    panel.controller.start_rect("side", rect)
    qtbot.waitUntil(lambda: len(outcomes) == 2 and not runner.is_running(), timeout=30000)
    timer.stop()
    assert outcomes == ["done", "cancelled"]  # it stopped at a progress point, not at the end
    assert len([t for t in ticks if t > cancelled_at]) >= 3
    assert not runner.is_running()
    assert panel.controller.draft.pending and panel.controller.draft.mask is None


def test_stop_cancels_a_running_grabcut(qtbot, panel, monkeypatch):
    ran_out = []

    def slow(image, rect, *, progress=None, **kwargs):
        for i in range(400):
            progress(i, 400)
            time.sleep(0.01)
        ran_out.append(True)  # not cancelled (whatever the machine's speed)
        raise AssertionError("not cancelled")

    monkeypatch.setattr(seg, "grabcut", slow)
    panel.controller.start_rect("side", animal_rect())
    assert panel.actions_by_name["cancel"].isEnabled()
    grabcut_ends = lambda name: name == "grabcut"  # noqa: E731 - not a thumbnail job ending
    with qtbot.waitSignal(panel.runner.finished, timeout=3000, check_params_cb=grabcut_ends):
        qtbot.wait(50)
        panel.actions_by_name["cancel"].trigger()
    assert not panel.runner.is_running("grabcut") and not ran_out  # cancelled
    assert panel.controller.draft.pending and panel.controller.draft.mask is None
    assert not panel.session.project.snapshots


def test_cut_on_the_real_herd_photo(qtbot, shared_data):
    from factories.shell_helpers import EXAMPLE

    photos = sorted((EXAMPLE / "images").glob("*")) if (EXAMPLE / "images").is_dir() else []
    photo = photos[0] if photos else shared_data / "herd-photos" / "horses.jpg"
    runner = JobRunner()
    panel = CutPanel(Session(one_view_project(photo)), runner)
    qtbot.addWidget(panel)
    panel.resize(900, 600)
    with qtbot.waitSignal(panel.image_loaded, timeout=10000):
        panel.show()
    width, height = panel.canvas.image_size()
    rect = (width // 4, height // 4, width // 2, height // 2)
    draft = cut_rectangle(qtbot, panel, rect)
    assert draft.has_mask
    # The drag lands on screen pixels: the rectangle is the intended one within a pixel
    # of the view, and the mask stays inside the rectangle the user dragged (GrabCut's
    # contract: outside the rectangle is sure background).
    screen_pixel = 1 / panel.canvas.zoom()
    assert draft.rect == pytest.approx(rect, abs=screen_pixel + 1)
    x, y, w, h = draft.bbox
    rx, ry, rw, rh = draft.rect
    assert rx <= x and ry <= y and x + w <= rx + rw and y + h <= ry + rh
    assert panel.accept() in panel.session.project.snapshots
    runner.wait(10000)

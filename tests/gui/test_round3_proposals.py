"""Issue 22 (9): the proposal review list: each box's score, cut one, reject one or all,
keyboard driven (CVAT's automatic annotation review)."""

import pytest
from factories.shell_helpers import drag, line, shown_herd
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest


@pytest.fixture
def proposed(qtbot, tmp_path):
    panel, runner, animals = shown_herd(qtbot, tmp_path, (1300, 700))
    x, y, w, h = animals[0][0]
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((x, y), (x + w, y + h)))
    QTest.keyClick(panel.canvas, Qt.Key.Key_Return)
    with qtbot.waitSignal(panel.controller.proposals_changed, timeout=10000):
        QTest.keyClick(panel.canvas, Qt.Key.Key_S)
    qtbot.waitUntil(lambda: not runner.is_running(), timeout=10000)
    yield panel
    runner.wait(10000)


def test_the_review_list_shows_scores_and_is_keyboard_driven(qtbot, proposed):
    panel = proposed
    review = panel.proposal_list
    boxes = list(panel.controller.proposals)
    assert len(boxes) >= 2 and review.isVisible() and review.list.count() == len(boxes)
    assert all("score " in review.list.item(i).text() for i in range(len(boxes)))
    assert "–" not in review.list.item(0).text()  # a real score
    review.list.setFocus()
    QTest.keyClick(review.list, Qt.Key.Key_Down)
    assert panel.picker.focused == 1  # the box is drawn bolder on the photo
    assert (
        panel.overlays.proposal_items[1].pen().widthF()
        > panel.overlays.proposal_items[0].pen().widthF()
    )
    QTest.keyClick(review.list, Qt.Key.Key_Delete)  # reject it
    assert (
        len(panel.controller.proposals) == len(boxes) - 1
        and boxes[1] not in panel.controller.proposals
    )
    assert review.list.count() == len(boxes) - 1
    review.list.setCurrentRow(0)
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        QTest.keyClick(review.list, Qt.Key.Key_Return)  # cut it
    assert panel.controller.draft is not None and panel.controller.draft.has_mask
    QTest.keyClick(panel.canvas, Qt.Key.Key_Escape)
    left = len(panel.controller.proposals)
    qtbot.mouseClick(review.reject_all_button, Qt.MouseButton.LeftButton)
    assert panel.controller.proposals == [] and not review.isVisible()
    assert len(panel.controller.dismissed) >= left + 1


def test_cut_all_in_the_review_list_cuts_every_proposal_as_one_step(qtbot, proposed):
    panel = proposed
    boxes = list(panel.controller.proposals)
    before = len(panel.session.project.snapshots)
    steps = panel.session.undo_stack.count()
    with qtbot.waitSignal(panel.runner.finished, timeout=60000):
        qtbot.mouseClick(panel.proposal_list.accept_all_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: len(panel.session.project.snapshots) > before, timeout=10000)
    assert len(panel.session.project.snapshots) == before + len(boxes)
    assert panel.session.undo_stack.count() == steps + 1
    panel.session.undo_stack.undo()
    assert len(panel.session.project.snapshots) == before

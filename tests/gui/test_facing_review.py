"""Review facing: uncertain snapshots carry a badge, the review lists them first with the
skeleton's head marked, and H turns one animal's facing round (one undoable step) without
touching the others; the snapshot list's H does the same."""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
import pytest
from factories.shell_helpers import shown
from factories.synthetic_projects import horse_project
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication

from herdstudio.core.pose import heading
from herdstudio.core.project.model import Snapshot
from herdstudio.gui.facing_review import FacingReview, review_image
from herdstudio.gui.session import Session
from herdstudio.gui.snapshot_list import SnapshotList


def frontal() -> np.ndarray:
    """A tall, mirror-symmetric silhouette: an animal seen from the front."""
    mask = np.zeros((160, 160), np.uint8)
    cv2.ellipse(mask, (80, 95), (30, 55), 0, 0, 360, 1, -1)
    cv2.circle(mask, (80, 30), 16, 1, -1)
    return mask > 0


@pytest.fixture
def session(tmp_path):
    """Four template horses, h02 mirrored, one frontal animal; the heading applied."""
    project = horse_project(tmp_path / "horses", 4)
    mirrored = project.snapshots["h02"]
    project.snapshots["h02"] = dataclasses.replace(mirrored, mask=mirrored.mask[:, ::-1].copy())
    project.snapshots["front"] = Snapshot("front", "side", frontal(), (480, 0, 160, 160))
    heading.apply_heading(project, heading.compute_heading(project, "side"))
    return Session(project)


def test_uncertain_facing_carries_a_badge_in_the_snapshot_list(qtbot, session):
    listing = SnapshotList(session)
    qtbot.addWidget(listing)
    listing.set_view("side")
    qtbot.waitUntil(lambda: listing.is_filled)  # a few items per event-loop turn (issue 22)
    texts = {listing.list.item(i).text().split("\n")[0] for i in range(listing.list.count())}
    assert "front ⇄?" in texts and "h01" in texts
    front = next(i for i in range(listing.list.count()) if "front" in listing.list.item(i).text())
    assert "cannot tell" in listing.list.item(front).toolTip()


def test_review_lists_the_unsure_first_and_h_fixes_one(qtbot, session):
    project = session.project
    assert project.headings["side"].facing == "right"
    review = shown(qtbot, FacingReview(session))
    review.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is review, timeout=5000)
    assert review.ids()[0] == "front" and set(review.ids()) == set(project.snapshots)
    others = {sid: s.flipped for sid, s in project.snapshots.items() if sid != "h03"}
    review.list.item(review.ids().index("h03")).setSelected(True)
    review.list.setFocus()
    QTest.keyClick(review.list, Qt.Key.Key_H)
    assert project.snapshots["h03"].flipped  # it faces left now: mirrored to face the herd
    assert project.headings["side"].snapshots["h03"] == "left"
    assert "h03" in project.headings["side"].manual
    assert {sid: s.flipped for sid, s in project.snapshots.items() if sid != "h03"} == others
    assert "faces left" in review.status.text()
    assert "(by hand)" in review.list.item(review.ids().index("h03")).text()
    session.undo_stack.undo()  # one step: the facing and the flip
    assert not project.snapshots["h03"].flipped
    assert "h03" not in project.headings["side"].manual


def test_the_head_mark_is_on_the_side_the_skeleton_faces(session):
    image = review_image(session, "h02")  # faces left in the photo
    red = np.nonzero((image[..., 0] > 200) & (image[..., 1] < 80) & (image[..., 2] < 80))
    assert red[1].size and red[1].mean() < image.shape[1] / 2
    image = review_image(session, "h01")
    red = np.nonzero((image[..., 0] > 200) & (image[..., 1] < 80) & (image[..., 2] < 80))
    assert red[1].size and red[1].mean() > image.shape[1] / 2


def test_h_in_the_snapshot_list_fixes_the_facing_not_just_the_mirror(qtbot, session):
    listing = SnapshotList(session)
    qtbot.addWidget(listing)
    listing.set_view("side")
    listing.select("h02")  # faces left, mirrored to face the herd
    assert session.project.snapshots["h02"].flipped
    listing.actions_by_name["flip"].trigger()
    estimate = session.project.headings["side"]
    assert estimate.snapshots["h02"] == "right" and "h02" in estimate.manual
    assert not session.project.snapshots["h02"].flipped


def test_the_edit_menu_opens_the_review(qtbot, session, tmp_path, monkeypatch):
    from PySide6.QtCore import QSettings

    from herdstudio.gui.main_window import MainWindow
    from herdstudio.gui.recovery import RecoveryStore

    shown = []
    monkeypatch.setattr(FacingReview, "exec", lambda self: shown.append(self.ids()) or 0)
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    window = MainWindow(session, settings=settings, recovery=RecoveryStore(tmp_path / "rec"))
    qtbot.addWidget(window)
    edit_menu = next(a.menu() for a in window.menuBar().actions() if a.text() == "&Edit")
    assert window.actions_by_name["facing"] in edit_menu.actions()
    window.actions_by_name["facing"].trigger()
    assert shown and shown[0][0] == "front"

import pytest
from factories.shell_helpers import bone_point, shown
from PySide6.QtCore import QPoint, Qt
from PySide6.QtTest import QTest

from herdstudio.core.pose.template_json import load_template, template_to_json
from herdstudio.core.project.model import Project
from herdstudio.gui.panels.template_editor import TemplateEditor
from herdstudio.gui.panels.template_edits import set_offset
from herdstudio.gui.session import Session


def _drag(widget, start: QPoint, end: QPoint, steps: int = 5) -> None:
    QTest.mousePress(widget, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, start)
    for k in range(1, steps + 1):
        QTest.mouseMove(widget, start + (end - start) * (k / steps))
    QTest.mouseRelease(widget, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, end)


def test_template_editor_add_drag_save_reload(qtbot, tmp_path):
    session = Session(Project())
    editor = shown(qtbot, TemplateEditor(session), (1100, 700))
    editor.load("horse")
    editor.select("poll")
    qtbot.mouseClick(editor.add_button, Qt.MouseButton.LeftButton)
    added = editor.selected
    assert added not in load_template("horse").names
    assert editor.template.joints[editor.template.index(added)].parent == "poll"
    before = editor.template.joints[editor.template.index(added)].offset
    editor.canvas.fit()
    start = editor.canvas.handle_view_pos(added).toPoint()
    _drag(editor.canvas.viewport(), start, start + QPoint(0, 40))
    after = editor.template.joints[editor.template.index(added)].offset
    assert after[1] < before[1] - 1e-3  # dragged down on screen: y (up) decreased
    assert after[2] == before[2]  # depth along the side axis is kept
    path = editor.save(tmp_path / "my_horse.json")
    reloaded = load_template(path)
    assert template_to_json(reloaded) == template_to_json(editor.template)
    editor.load(path)
    assert template_to_json(editor.template) == template_to_json(reloaded)
    # the drag was one undo step (after undoing the reopen)
    session.undo_stack.undo()
    assert template_to_json(editor.template) == template_to_json(reloaded)
    session.undo_stack.undo()
    assert editor.template.joints[editor.template.index(added)].offset == before


def test_rename_remove_and_mirror_keep_the_template_valid(qtbot):
    session = Session(Project())
    editor = TemplateEditor(session)
    qtbot.addWidget(editor)
    editor.show()
    editor.load("horse")
    editor.select("stifle_r")
    editor.form.name.setText("knee_back_r")
    editor.form.name.editingFinished.emit()
    names = editor.template.names
    assert "knee_back_r" in names and "stifle_r" not in names
    assert editor.template.joints[editor.template.index("hock_r")].parent == "knee_back_r"
    mirror = editor.template.joints[editor.template.index("knee_back_r")].mirror
    assert editor.template.joints[editor.template.index(mirror)].mirror == "knee_back_r"
    hock = editor.template.joints[editor.template.index("hock_r")]
    editor.select("knee_back_r")
    qtbot.mouseClick(editor.remove_button, Qt.MouseButton.LeftButton)
    assert "knee_back_r" not in editor.template.names
    assert mirror not in editor.template.names  # the mirror partner goes with it
    moved = editor.template.joints[editor.template.index("hock_r")]
    assert moved.parent == "hip_r"
    assert moved.length > hock.length
    # a bad edit (zero-length bone) is refused with a message, nothing changes
    count = session.undo_stack.count()
    editor.select("hock_r")
    editor.apply("bad", set_offset, "hock_r", (0.0, 0.0, 0.0))
    assert session.undo_stack.count() == count
    assert "length" in editor.status.text()


def _panel(qtbot, tmp_path, n=2):
    from factories.synthetic_projects import horse_project

    from herdstudio.gui.panels.skeleton_panel import SkeletonPanel
    from herdstudio.gui.workers import JobRunner

    session = Session(horse_project(tmp_path / "proj", n))
    runner = JobRunner()
    panel = shown(qtbot, SkeletonPanel(session, runner), (1200, 800))
    return session, runner, panel


@pytest.mark.slow
def test_fit_then_drag_a_bone_changes_pose_and_iou_and_undo_reverts(qtbot, tmp_path):
    session, runner, panel = _panel(qtbot, tmp_path)
    page = panel.fit_page
    assert page.snapshot_id == "h01" and page.iou_label.text() == "not fitted"
    with qtbot.waitSignal(runner.finished, timeout=20000):
        qtbot.mouseClick(page.fit_button, Qt.MouseButton.LeftButton)
    fitted = session.project.fits["h01"]
    assert fitted.iou > 0.85 and not fitted.manual
    assert page.iou_label.text().startswith("IoU")
    canvas = page.canvas
    start = bone_point(canvas, "elbow_r", "knee_r")
    _drag(canvas.viewport(), start, start + QPoint(35, 0), steps=6)
    dragged = session.project.fits["h01"]
    assert dragged is not fitted and dragged.manual
    assert dragged.pose["elbow_r"] != fitted.pose["elbow_r"]
    assert dragged.iou != fitted.iou
    assert "elbow_r" in dragged.locked  # a joint turned by hand is kept by a refit
    assert session.undo_stack.undoText() == "Turn elbow_r of h01"
    session.undo_stack.undo()
    assert session.project.fits["h01"] is fitted
    assert page.iou_label.text() == f"IoU {fitted.iou:.3f}"


@pytest.mark.slow
def test_lock_and_refit_keep_the_locked_joint(qtbot, tmp_path):
    session, runner, panel = _panel(qtbot, tmp_path)
    page = panel.fit_page
    with qtbot.waitSignal(runner.finished, timeout=20000):
        page.fit_button.click()
    canvas = page.canvas
    # click (no drag) on the upper hind leg selects the joint that turns it
    point = bone_point(canvas, "hip_r", "stifle_r")
    QTest.mouseClick(
        canvas.viewport(), Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, point
    )
    assert page.selected_joint == "hip_r"
    qtbot.mouseClick(page.lock_button, Qt.MouseButton.LeftButton)
    locked = session.project.fits["h01"]
    assert locked.locked == ("hip_r",)
    start = bone_point(canvas, "stifle_r", "hock_r")
    _drag(canvas.viewport(), start, start + QPoint(0, -30))
    turned = session.project.fits["h01"]
    with qtbot.waitSignal(runner.finished, timeout=20000):
        qtbot.mouseClick(page.refit_button, Qt.MouseButton.LeftButton)
    refit = session.project.fits["h01"]
    assert refit is not turned
    for joint in turned.locked:
        assert refit.pose[joint] == pytest.approx(turned.pose[joint], abs=1e-9)
    assert set(refit.locked) == set(turned.locked) >= {"hip_r"}
    session.undo_stack.undo()
    assert session.project.fits["h01"] is turned


@pytest.mark.slow
def test_fit_all_fits_every_snapshot_in_one_step(qtbot, tmp_path):
    session, runner, panel = _panel(qtbot, tmp_path, n=3)
    page = panel.fit_page
    with qtbot.waitSignal(runner.finished, timeout=30000):
        qtbot.mouseClick(page.fit_all_button, Qt.MouseButton.LeftButton)
    assert set(session.project.fits) == {"h01", "h02", "h03"}
    captions = [page.strip.item(i).text() for i in range(page.strip.count())]
    assert all(c != "—" for c in captions)
    assert session.undo_stack.count() == 1


def test_link_views_plots_the_cost_of_every_shift(qtbot, tmp_path):
    from factories.synthetic_projects import horse_project

    from herdstudio.core.pose.fitting import angles_pose
    from herdstudio.core.project.model import Cycle, Fit, Snapshot, View
    from herdstudio.gui.panels.skeleton_panel import SkeletonPanel
    from herdstudio.gui.workers import JobRunner

    project = horse_project(tmp_path / "proj", 3)
    project.views["top"] = View("top", "images/side.png", axis="top", template="horse")
    horse = load_template("horse")
    placement = {"tx": 70.0, "ty": 80.0, "scale": 28.0, "flip": 0.0}
    for k, sid in enumerate(list(project.snapshots)):
        top = f"t{k}"
        old = project.snapshots[sid]
        project.snapshots[top] = Snapshot(top, "top", old.mask, old.bbox)
        pose = angles_pose(horse, {"elbow_r": 20.0 * k, "stifle_r": -15.0 * k}, "side")
        for s in (sid, top):
            project.fits[s] = Fit(s, "horse", pose, placement, 0.9, "")
    project.cycles["side"] = Cycle(
        "side", ("h01", "h02", "h03"), "full", 0, {}, (), ("h01", "h02"), ""
    )
    project.cycles["top"] = Cycle("top", ("t1", "t2", "t0"), "full", 0, {}, (), ("t1", "t2"), "")
    session, runner = Session(project), JobRunner()
    panel = SkeletonPanel(session, runner)
    qtbot.addWidget(panel)
    panel.show()
    page = panel.fit_page
    assert page.link_side.isVisible() and page.link_plot.bars is None
    with qtbot.waitSignal(runner.finished, timeout=20000):
        qtbot.mouseClick(page.link_button, Qt.MouseButton.LeftButton)
    link = session.project.link
    assert link is not None and link.views == ("side", "top")
    assert link.shift == 2 and not link.reversed  # t1, t2, t0 is h01.. shifted by two
    heights = page.link_plot.bars.opts["height"]
    assert len(heights) == len(link.costs) and min(heights) == heights[link.shift]
    session.undo_stack.undo()
    assert session.project.link is None and page.link_plot.bars is None


def test_use_an_edited_template_for_the_view(qtbot, tmp_path):
    session, _runner, panel = _panel(qtbot, tmp_path)
    editor = panel.editor
    panel.tabs.setCurrentIndex(1)
    assert editor.template.name == "horse" and editor.path is None
    assert panel.use_template_for_view()  # the unchanged built-in: nothing to save
    assert session.project.views["side"].template == "horse"
    editor.select("muzzle")
    qtbot.mouseClick(editor.add_button, Qt.MouseButton.LeftButton)
    qtbot.mouseClick(panel.use_button, Qt.MouseButton.LeftButton)
    assert "Save" in panel.use_status.text()
    assert session.project.views["side"].template == "horse"
    path = editor.save(tmp_path / "proj" / "templates" / "horse_plus.json")
    qtbot.mouseClick(panel.use_button, Qt.MouseButton.LeftButton)
    assert session.project.views["side"].template == "templates/horse_plus.json"
    assert path.is_file()
    session.undo_stack.undo()
    assert session.project.views["side"].template == "horse"

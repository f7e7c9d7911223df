"""Issue 22 (7): the small defects a person met, each driven through the real widgets."""

import warnings

import numpy as np
import pytest
from factories.shell_helpers import (
    EXAMPLE,
    animal_rect,
    bone_point,
    drag,
    export_dialog,
    line,
    one_view_project,
    ordered_session,
    shown,
    shown_cut_panel,
    write_photo,
)
from factories.synthetic_projects import ellipse_project
from PySide6.QtCore import QEvent, QPoint, QSettings, Qt, QTimer
from PySide6.QtGui import QColor, QKeyEvent, QPixmap
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QFileDialog, QLineEdit, QToolButton

from herdstudio.core.project.disk import io as project_io
from herdstudio.core.project.model import Project
from herdstudio.gui.edits import add_snapshot
from herdstudio.gui.main_window import MainWindow
from herdstudio.gui.panels.cycle_strip import ThumbStrip
from herdstudio.gui.panels.graph_panel import GraphPanel
from herdstudio.gui.panels.template_editor import TemplateEditor
from herdstudio.gui.recovery import RecoveryStore
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner

LEFT, NONE = Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier


def _window(qtbot, tmp_path) -> MainWindow:
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    window = MainWindow(settings=settings, recovery=RecoveryStore(tmp_path / "recovery"))
    window.errors = []
    window.show_error = lambda title, message: window.errors.append(message)
    window.ask_save_changes = lambda: "discard"
    window.ask_views = lambda photos: (["side"] * len(photos), ["quadruped"] * len(photos))
    qtbot.addWidget(window)
    return window


def _activate(qtbot, widget) -> None:
    widget.show()
    qtbot.waitExposed(widget)
    widget.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is widget, timeout=3000)


# -- the fit page's Lock button ---------------------------------------------------------


def test_the_lock_state_of_a_joint_shows_on_its_button(qtbot, fitted):
    session, _runner, page = fitted
    canvas = page.canvas

    def click_bone(parent, child):
        QTest.mouseClick(canvas.viewport(), LEFT, NONE, bone_point(canvas, parent, child))

    click_bone("hip_r", "stifle_r")
    unlocked = page.lock_button.text()
    assert "hip_r" in unlocked and not page.lock_button.isChecked()
    QTest.keyClick(canvas.viewport(), Qt.Key.Key_L)
    assert session.project.fits["h01"].locked == ("hip_r",)
    assert page.lock_button.isChecked() and page.lock_button.text() != unlocked
    assert "locked" in page.lock_button.text()
    click_bone("elbow_r", "knee_r")  # another joint: its own, unlocked, state
    assert "locked" not in page.lock_button.text() and not page.lock_button.isChecked()
    click_bone("hip_r", "stifle_r")
    assert "locked" in page.lock_button.text() and page.lock_button.isChecked()


# -- the cut panel: colours, labels, the Untitled message -------------------------------


def _mask(w=30, h=24):
    mask = np.zeros((h, w), bool)
    mask[4:-4, 4:-4] = True
    return mask


def test_snapshot_colors_stay_after_a_delete(qtbot, tmp_path):
    session = Session(one_view_project(write_photo(tmp_path / "herd.png")))
    panel, runner = shown_cut_panel(qtbot, session)
    for k in range(3):
        add_snapshot(session, "side", _mask(), (10 + 60 * k, 20, 30, 24))
    colors = {
        sid: panel.overlays.snapshot_items(sid).label.brush().color().name()
        for sid in ("s01", "s02", "s03")
    }
    assert len(set(colors.values())) == 3
    panel.snapshots.select("s01")
    delete = panel.snapshots.actions_by_name["delete"].associatedObjects()
    button = next(w for w in delete if isinstance(w, QToolButton))
    qtbot.mouseClick(button, LEFT)
    assert "s01" not in session.project.snapshots
    for sid in ("s02", "s03"):
        assert panel.overlays.snapshot_items(sid).label.brush().color().name() == colors[sid]
    runner.wait(5000)


def _luminance(image, rect) -> np.ndarray:
    values = []
    for y in range(rect.top(), rect.bottom()):
        for x in range(rect.left(), rect.right()):
            c = QColor(image.pixel(x, y))
            values.append(0.299 * c.red() + 0.587 * c.green() + 0.114 * c.blue())
    return np.array(values)


def test_a_light_label_is_readable_on_a_light_photo(qtbot, tmp_path):
    white = np.full((220, 320, 3), 250, np.uint8)
    session = Session(one_view_project(write_photo(tmp_path / "snow.png", white)))
    panel, runner = shown_cut_panel(qtbot, session)
    for k in range(4):  # s04 is drawn in the palette's yellow
        add_snapshot(session, "side", _mask(), (10 + 70 * k, 60, 30, 24))
    label = panel.overlays.snapshot_items("s04").label
    assert QColor(label.brush().color()).lightness() > 140  # a light colour
    qtbot.wait(50)
    view_rect = panel.canvas.mapFromScene(label.sceneBoundingRect()).boundingRect()
    grabbed = panel.canvas.viewport().grab().toImage()
    shades = _luminance(grabbed, view_rect.intersected(grabbed.rect()))
    assert shades.size and shades.min() < 90  # a dark backdrop behind the light text
    runner.wait(5000)


def test_an_accepted_cut_of_an_untitled_project_is_not_said_saved(qtbot, tmp_path):
    session = Session(one_view_project(write_photo(tmp_path / "herd.png")))
    assert session.project.folder is None
    panel, runner = shown_cut_panel(qtbot, session)
    x, y, w, h = animal_rect()
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((x, y), (x + w, y + h)))
    QTest.keyClick(panel.canvas, Qt.Key.Key_Return)
    assert len(session.project.snapshots) == 1
    assert "saved in the project" not in panel.status.text()
    assert "not on disk" in panel.status.text()
    runner.wait(5000)


# -- the first Save's folder dialog -----------------------------------------------------


def test_the_first_save_takes_a_typed_new_folder_name(qtbot, tmp_path):
    window = _window(qtbot, tmp_path)
    cut = window.panels["cut"]
    with qtbot.waitSignal(cut.image_loaded, timeout=5000):
        assert window.new_project([write_photo(tmp_path / "herd.png")])
    _activate(qtbot, window)
    base = tmp_path / "projects"
    base.mkdir()
    tries = []

    def answer() -> None:
        dialog = QApplication.activeModalWidget()
        if dialog is None:
            return
        tries.append(1)
        if not isinstance(dialog, QFileDialog) or len(tries) > 20:
            dialog.reject()  # a "folder not found" box, or a dialog that keeps refusing
            return
        edit = dialog.findChild(QLineEdit, "fileNameEdit")
        if len(tries) == 1:
            dialog.setDirectory(str(base))
            edit.setText("herd.herd")
        # posted, so a box the dialog may open runs outside this slot and the timer
        # can close it
        for kind in (QEvent.Type.KeyPress, QEvent.Type.KeyRelease):
            QApplication.postEvent(edit, QKeyEvent(kind, Qt.Key.Key_Return, NONE))

    timer = QTimer()
    timer.timeout.connect(answer)
    timer.start(50)
    try:
        QTest.keyClick(window, Qt.Key.Key_S, Qt.KeyboardModifier.ControlModifier)
    finally:
        timer.stop()
    assert (base / "herd.herd" / "project.json").is_file()
    assert window.session.project.folder == base / "herd.herd"
    assert not window.errors


# -- Unpin order keeps the example's own pin --------------------------------------------


def test_unpin_order_keeps_the_projects_own_pin(qtbot):
    project = project_io.load_project(EXAMPLE)
    assert project.constraints["side"].pinned == ("f07",)
    session = Session(project)
    runner = JobRunner()
    panel = shown(qtbot, GraphPanel(session, runner), (1300, 850))
    strip = panel.strip
    qtbot.waitUntil(lambda: strip.count() >= 6, timeout=20000)
    start = strip.visualItemRect(strip.item(0)).center()
    end = strip.visualItemRect(strip.item(2)).center() + QPoint(20, 0)
    QTest.mousePress(strip.viewport(), LEFT, NONE, start)
    for k in range(1, 7):
        QTest.mouseMove(strip.viewport(), start + (end - start) * (k / 6))
    QTest.mouseRelease(strip.viewport(), LEFT, NONE, end)
    qtbot.waitUntil(lambda: not runner.is_running(), timeout=30000)
    assert len(session.project.constraints["side"].pinned) > 1  # the hand-made order
    qtbot.mouseClick(panel.unpin_button, LEFT)
    assert session.project.constraints["side"].pinned == ("f07",)
    qtbot.mouseClick(panel.unpin_button, LEFT)  # again: no pin at all
    assert "side" not in session.project.constraints
    runner.wait(30000)


# -- a core warning in the status line -------------------------------------------------


@pytest.mark.filterwarnings("always::herdstudio.core.errors.HerdstudioWarning")
def test_a_core_warning_is_reported_in_the_status_line(qtbot, tmp_path, monkeypatch, recwarn):
    from herdstudio.core.errors import HerdstudioWarning
    from herdstudio.core.order import ordering

    project = ellipse_project(tmp_path / "proj", 7)
    project_io.save_project(project, tmp_path / "proj")
    compute = ordering.compute_distances

    def warning_compute(*args, **kwargs):
        warnings.warn(HerdstudioWarning("s03: a core warning for the user"), stacklevel=1)
        return compute(*args, **kwargs)

    monkeypatch.setattr(ordering, "compute_distances", warning_compute)
    window = _window(qtbot, tmp_path)
    assert window.open_project(tmp_path / "proj")
    window.resize(1400, 860)
    window.show()
    window.show_panel("graph")
    graph = window.panels["graph"]
    messages = []
    window.statusBar().messageChanged.connect(messages.append)
    qtbot.mouseClick(graph.recompute_button, LEFT)
    qtbot.waitUntil(lambda: "side" in window.session.project.cycles, timeout=60000)
    qtbot.waitUntil(lambda: any("core warning" in m for m in messages), timeout=5000)
    assert any("s03" in m for m in messages)
    assert any(issubclass(w.category, HerdstudioWarning) for w in recwarn)  # and kept here
    window.runner.wait(30000)


# -- the export dialog ------------------------------------------------------------------


def _export(qtbot, dialog, runner, button=None) -> None:
    with qtbot.waitSignal(runner.finished, timeout=60000):
        qtbot.mouseClick(button or dialog.export_button, LEFT)


def test_export_refusal_lists_the_files_and_replaces_them_when_asked(qtbot, tmp_path):
    session = ordered_session(tmp_path / "proj")
    dialog, runner = export_dialog(qtbot, session)
    dialog.show()
    qtbot.waitExposed(dialog)
    out = tmp_path / "out"
    (out / "frames").mkdir(parents=True)
    mine = out / "sprites.png"
    mine.write_bytes(b"my own sheet")
    dialog.folder.setText(str(out))
    size = dialog.size()
    _export(qtbot, dialog, runner)
    text = dialog.message.text()
    assert dialog.result is None and mine.read_bytes() == b"my own sheet"
    assert "sprites.png" in text and "--overwrite" not in text
    assert "e06060" in text  # shown as an error
    assert dialog.replace_button.isVisible()
    assert dialog.size() == size
    _export(qtbot, dialog, runner, dialog.replace_button)
    assert dialog.result is not None and mine.read_bytes() != b"my own sheet"
    assert not dialog.replace_button.isVisible()
    assert dialog.size() == size
    _export(qtbot, dialog, runner)  # a second run keeps the size too
    assert dialog.result is not None and dialog.size() == size


def test_an_export_failure_is_shown_as_an_error(qtbot, tmp_path):
    session = ordered_session(tmp_path / "proj")
    dialog, runner = export_dialog(qtbot, session)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    dialog.folder.setText(str(blocker / "out"))
    with qtbot.waitSignal(runner.failed, timeout=60000):
        qtbot.mouseClick(dialog.export_button, LEFT)
    runner.wait(10000)
    assert dialog.message.text().startswith("Export failed")
    assert "e06060" in dialog.message.styleSheet()


# -- strips and trees -------------------------------------------------------------------


def test_strip_captions_sit_at_one_height(qtbot):
    strip = ThumbStrip(icon=56)
    qtbot.addWidget(strip)
    shapes = [(56, 20), (20, 56), (56, 56), (40, 30)]
    entries = []
    for k, (w, h) in enumerate(shapes):
        pixmap = QPixmap(w, h)
        pixmap.fill(QColor(200, 80, 40))
        entries.append((f"s{k}", f"s{k}", pixmap, ""))
    strip.set_items(entries)
    strip.show()
    qtbot.waitExposed(strip)
    heights = {strip.item(i).icon().pixmap(56, 56).height() for i in range(strip.count())}
    assert heights == {56}


def test_joint_names_are_not_clipped_in_the_template_tree(qtbot, tmp_path):
    editor = shown(qtbot, TemplateEditor(Session(Project())), (1400, 800))
    for name in ("horse", "quadruped", "goose", "elephant"):
        editor.load(name, undoable=False)
        qtbot.wait(10)
        tree, width = editor.tree, editor.tree.viewport().width()
        for joint, item in editor._items.items():
            rect = tree.visualItemRect(item)
            text = tree.fontMetrics().horizontalAdvance(joint)
            assert rect.left() + text <= width, (name, joint, rect, width)

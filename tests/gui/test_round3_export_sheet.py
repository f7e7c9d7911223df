"""Issue 22 (9): the export dialog's sheet layout (packed, or rows x columns) and preview."""

import json

import pytest
from factories.shell_helpers import export_dialog, ordered_session
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest

from herdstudio.core.animate.sprites import build_sprites


@pytest.fixture
def exporting(qtbot, tmp_path):
    """The export dialog shown on an ordered project with its sprites built, its runner."""
    session = ordered_session(tmp_path / "proj")
    sprites = {"side": build_sprites(session.project, "side", max_side=120)}
    dialog, runner = export_dialog(qtbot, session, settings={"sprites": sprites})
    dialog.show()
    qtbot.waitExposed(dialog)
    yield dialog, runner
    runner.wait(10000)


def test_a_grid_sheet_from_the_dialog_with_its_preview(qtbot, tmp_path, exporting):
    dialog, runner = exporting
    sheet = dialog.sheet
    assert sheet.preview.pixmap() is not None and not sheet.preview.pixmap().isNull()
    packed = sheet.sheet_size
    assert not sheet.columns.isEnabled()
    sheet.layout_box.setFocus()
    QTest.keyClick(sheet.layout_box, Qt.Key.Key_Down)  # Grid
    assert sheet.columns.isEnabled()
    sheet.columns.selectAll()
    QTest.keyClicks(sheet.columns, "3")  # (Enter would export: the dialog's default)
    assert sheet.columns.value() == 3 and "2 rows" in sheet.rows.text()
    assert sheet.sheet_size != packed
    out = tmp_path / "out"
    dialog.folder.setText(str(out))
    assert not runner.is_running()
    with qtbot.waitSignal(runner.finished, timeout=60000):
        qtbot.mouseClick(dialog.export_button, Qt.MouseButton.LeftButton)
    assert dialog.result is not None, dialog.message.text()
    frames = json.loads((out / "sprites.json").read_text())["frames"]
    xs = sorted({f["frame"]["x"] for f in frames.values()})
    ys = sorted({f["frame"]["y"] for f in frames.values()})
    assert len(xs) == 3 and len(ys) == 2  # 3 columns, 2 rows of equal cells


def test_the_frame_file_pattern_names_the_frames(qtbot, tmp_path, exporting):
    dialog, runner = exporting
    field = dialog.sheet.pattern
    qtbot.keyClicks(field, "{nope}")
    assert "not valid" in dialog.sheet.example.text()
    assert "e06060" in dialog.sheet.example.styleSheet()
    field.clear()
    qtbot.keyClicks(field, "{view}-{frame:03d}")
    assert dialog.sheet.example.text().startswith("frames/side-001.png, frames/side-002.png")
    out = tmp_path / "out"
    dialog.folder.setText(str(out))
    with qtbot.waitSignal(runner.finished, timeout=60000):
        qtbot.mouseClick(dialog.export_button, Qt.MouseButton.LeftButton)
    assert dialog.result is not None, dialog.message.text()
    names = sorted(p.name for p in (out / "frames").iterdir())
    assert names == [f"side-{k:03d}.png" for k in range(1, 7)]
    poses = (out / "poses.json").read_text()
    assert "frames/side-001.png" in poses

import json

from factories.shell_helpers import export_dialog, ordered_session
from factories.synthetic_projects import ellipse_project
from PySide6.QtCore import Qt

from herdstudio.gui.export_dialog import ExportDialog
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner


def test_export_from_the_dialog_writes_every_format(qtbot, tmp_path):
    session = ordered_session(tmp_path / "proj")
    dialog, runner = export_dialog(qtbot, session)
    out = tmp_path / "out"
    (out).mkdir()
    (out / "keep.txt").write_text("mine")
    dialog.folder.clear()
    qtbot.keyClicks(dialog.folder, str(out))
    with qtbot.waitSignal(runner.finished, timeout=60000):
        qtbot.mouseClick(dialog.export_button, Qt.MouseButton.LeftButton)
    assert dialog.result is not None, dialog.message.text()
    names = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    for expected in (
        "sprites.png",
        "sprites.json",
        "preview.gif",
        "preview.apng",
        "player.html",
        "poses.json",
        "sprites.tres",
        "keep.txt",
    ):
        assert expected in names
    assert sum(n.startswith("frames/") for n in names) == 6
    sheet = json.loads((out / "sprites.json").read_text())
    assert sorted(sheet["frames"], key=int) == [str(i) for i in range(6)]
    assert "Wrote" in dialog.message.text()
    assert dialog.open_button.isEnabled()


def test_unticking_formats_limits_the_export_and_none_disables_it(qtbot, tmp_path):
    session = ordered_session(tmp_path / "proj")
    dialog, runner = export_dialog(qtbot, session)
    dialog.folder.setText(str(tmp_path / "gifonly"))
    for fmt, box in dialog.checks.items():
        if fmt != "gif":
            box.click()
    assert dialog.formats() == ("gif",)
    with qtbot.waitSignal(runner.finished, timeout=60000):
        dialog.export_button.click()
    files = {p.name for p in (tmp_path / "gifonly").iterdir()}
    assert "preview.gif" in files and "sprites.png" not in files
    dialog.checks["gif"].click()
    assert not dialog.export_button.isEnabled()


def test_no_cycle_disables_export_and_says_why(qtbot, tmp_path):
    session = Session(ellipse_project(tmp_path / "proj", 6))  # cut out, not ordered
    dialog = ExportDialog(session, JobRunner())
    qtbot.addWidget(dialog)
    dialog.show()
    assert not dialog.export_button.isEnabled()
    assert "No motion cycle" in dialog.export_button.toolTip()
    assert "Graph panel" in dialog.message.text()


def test_export_from_the_window_starts_from_the_playback_settings(qtbot, tmp_path, monkeypatch):
    from PySide6.QtCore import QSettings

    from herdstudio.gui import export_dialog
    from herdstudio.gui.main_window import MainWindow
    from herdstudio.gui.recovery import RecoveryStore

    settings = QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat)
    window = MainWindow(
        ordered_session(tmp_path / "proj"),
        settings=settings,
        recovery=RecoveryStore(tmp_path / "r"),
    )
    qtbot.addWidget(window)
    errors = []
    window.show_error = lambda title, message: errors.append(message)
    window.show_panel("playback")
    controls = window.panels["playback"].controls
    controls.speed.setValue(2.5)
    controls.inbetween.setCurrentIndex(controls.inbetween.findData("dissolve"))
    controls.mode.setCurrentIndex(controls.mode.findData("pingpong"))
    shown = []
    monkeypatch.setattr(export_dialog.ExportDialog, "exec", lambda self: shown.append(self))
    window.actions_by_name["export"].trigger()
    (dialog,) = shown
    assert dialog.speed.value() == 2.5
    assert dialog.inbetween.currentData() == "dissolve"
    assert dialog.mode.currentData() == "pingpong"
    assert dialog.export_button.isEnabled()
    # a failing export is reported once: in the dialog, not in a second window dialog
    dialog.folder.setText(str(tmp_path / "proj" / "project.json" / "x"))
    (tmp_path / "proj").mkdir(exist_ok=True)
    (tmp_path / "proj" / "project.json").write_text("{}")
    window.runner.wait(30000)
    is_export = lambda name, *_: name == "export"  # noqa: E731
    with qtbot.waitSignal(window.runner.failed, timeout=60000, check_params_cb=is_export):
        qtbot.mouseClick(dialog.export_button, Qt.MouseButton.LeftButton)
    assert dialog.message.text().startswith("Export failed")
    assert errors == []
    window.runner.wait(10000)


def _export_frames_only(qtbot, dialog, runner, out) -> None:
    dialog.folder.setText(str(out))
    for fmt, box in dialog.checks.items():
        if box.isChecked() != (fmt == "frames"):
            box.click()
    with qtbot.waitSignal(runner.finished, timeout=60000):
        qtbot.mouseClick(dialog.export_button, Qt.MouseButton.LeftButton)


def test_output_options_scale_the_frames_and_a_foreign_file_needs_overwrite(qtbot, tmp_path):
    from PIL import Image

    session = ordered_session(tmp_path / "proj")
    dialog, runner = export_dialog(qtbot, session)
    _export_frames_only(qtbot, dialog, runner, tmp_path / "plain")
    first = sorted((tmp_path / "plain" / "frames").iterdir())[0]
    with Image.open(first) as image:
        plain = image.size
    dialog.output.scale.setValue(2.0)
    dialog.output.resample.setCurrentIndex(dialog.output.resample.findData("nearest"))
    out = tmp_path / "big"
    (out / "frames").mkdir(parents=True)
    (out / "frames" / first.name).write_bytes(b"my own retouched frame")
    _export_frames_only(qtbot, dialog, runner, out)
    assert dialog.result is None and first.name in dialog.message.text()  # refused, named
    assert (out / "frames" / first.name).read_bytes() == b"my own retouched frame"
    dialog.output.overwrite.click()  # "Replace files herdstudio did not write"
    assert dialog.output.options()["overwrite"]
    _export_frames_only(qtbot, dialog, runner, out)
    assert dialog.result is not None, dialog.message.text()
    with Image.open(out / "frames" / first.name) as big:
        assert big.size == (2 * plain[0], 2 * plain[1])


def test_one_body_size_is_ticked_for_a_new_project_and_unticking_keeps_photo_sizes(qtbot, tmp_path):
    import dataclasses

    import numpy as np
    from PIL import Image

    session = ordered_session(tmp_path / "proj")
    project = session.project
    first = project.snapshots[project.cycles["side"].order[0]]
    big = np.kron(first.mask, np.ones((2, 2), bool))  # one animal twice as near
    x, y, w, h = first.bbox
    project.snapshots[first.id] = dataclasses.replace(first, mask=big, bbox=(x, y, 2 * w, 2 * h))
    dialog, runner = export_dialog(qtbot, session)
    assert dialog.output.normalize.isChecked()
    assert dialog.output.options()["normalize_size"] is True

    def areas(folder) -> list[int]:
        out = []
        for path in sorted((folder / "frames").iterdir()):
            with Image.open(path) as image:
                out.append(int((np.asarray(image.convert("RGBA"))[..., 3] > 127).sum()))
        return out

    _export_frames_only(qtbot, dialog, runner, tmp_path / "one")
    dialog.output.normalize.click()
    assert dialog.output.options()["normalize_size"] is False
    _export_frames_only(qtbot, dialog, runner, tmp_path / "photo")
    one, photo = areas(tmp_path / "one"), areas(tmp_path / "photo")
    assert max(photo) / min(photo) > 1.5 * max(one) / min(one)


def test_the_default_folder_is_beside_the_saved_project_and_exports(qtbot, tmp_path):
    """The output rule refuses a folder inside the project: the default lies beside it."""
    from herdstudio.core.project.disk.io import save_project

    session = ordered_session(tmp_path / "proj")
    save_project(session.project, tmp_path / "herd.herd")
    dialog, runner = export_dialog(qtbot, session)
    assert dialog.folder.text() == str(tmp_path / "herd-export")
    with qtbot.waitSignal(runner.finished, timeout=60000):
        qtbot.mouseClick(dialog.export_button, Qt.MouseButton.LeftButton)
    assert dialog.result is not None, dialog.message.text()
    assert (tmp_path / "herd-export" / "sprites.png").is_file()

import json

from PySide6.QtCore import Qt
from synthetic_projects import ellipse_project, true_phase

from herdstudio.core.project.model import Cycle
from herdstudio.gui.export_dialog import ExportDialog
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner


def _ordered_session(tmp_path) -> Session:
    project = ellipse_project(tmp_path / "proj", 6)
    order = tuple(sorted(project.snapshots, key=lambda s: true_phase(project, s)))
    project.cycles["side"] = Cycle(
        "side",
        order,
        "full",
        0.5,
        {"Cs": 0.1, "Cu": 0.0, "Cd": 0.5},
        (),
        (order[0], order[3]),
        "test",
    )
    return Session(project)


def test_export_from_the_dialog_writes_every_format(qtbot, tmp_path):
    session = _ordered_session(tmp_path)
    runner = JobRunner()
    dialog = ExportDialog(session, runner)
    qtbot.addWidget(dialog)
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
    session = _ordered_session(tmp_path)
    runner = JobRunner()
    dialog = ExportDialog(session, runner)
    qtbot.addWidget(dialog)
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


def test_export_without_a_cycle_reports_the_error(qtbot, tmp_path):
    session = Session(ellipse_project(tmp_path / "proj", 4))
    runner = JobRunner()
    dialog = ExportDialog(session, runner)
    qtbot.addWidget(dialog)
    dialog.folder.setText(str(tmp_path / "none"))
    with qtbot.waitSignal(runner.finished, timeout=20000):
        dialog.export_button.click()
    assert dialog.result is None
    assert "failed" in dialog.message.text().lower()
    assert "cycle" in dialog.message.text().lower()

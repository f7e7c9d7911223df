"""The export dialog: pick formats and a folder, run ``core.export.export_project``.

The export runs in the JobRunner on a detached copy of the project, with progress and
Cancel; the dialog then lists what was written. Nothing in the project changes, so an
export is not an undo step. It starts from the playback panel's settings (speed, play
mode, in-betweens: ``settings``), so what is exported is what was just watched; Export
stays disabled, its tooltip saying why, until a view has a cycle. An export's error is
shown once, in the dialog (the window does not pop a second one).
"""

from __future__ import annotations

import html
import os
from dataclasses import dataclass
from pathlib import Path

from PySide6.QtCore import Qt, QUrl
from PySide6.QtGui import QDesktopServices
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFileDialog,
    QFormLayout,
    QFrame,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QProgressBar,
    QPushButton,
    QScrollArea,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from herdstudio.core.errors import ExportError
from herdstudio.core.export.folder import FORMATS, ExportResult, export_project
from herdstudio.core.export.readable import RESAMPLES
from herdstudio.core.pipeline import is_current
from herdstudio.core.project.model import PARAMETER_RANGES, Progress
from herdstudio.gui.export_sheet import SheetOptions
from herdstudio.gui.forms import choice_combo
from herdstudio.gui.panels.background import detached
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner

FORMAT_TEXT = {
    "sheet": ("Sprite sheet", "sprites.png + sprites.json (Aseprite JSON; Phaser, Pixi)"),
    "frames": ("Frames", "frames/<view>_<NN>.png, one PNG per frame"),
    "gif": ("GIF preview", "preview.gif, all views side by side"),
    "apng": ("APNG preview", "preview.apng, full alpha"),
    "player": ("Web player", "player.html: one file, plays in any browser"),
    "poses": ("Poses", "poses.json: each joint's quaternion per frame"),
    "godot": ("Godot", "sprites.tres: a SpriteFrames resource"),
    "bvh": ("BVH", "motion.bvh: the skeleton's motion (3-D from two linked views), for Blender"),
}
MODES = (("auto", "Auto (ping-pong a half cycle)"), ("loop", "Loop"), ("pingpong", "Ping-pong"))
INBETWEENS = (("none", "None"), ("dissolve", "Cross-dissolve"), ("morph", "Morph"))
JOB = "export"
MESSAGE_LINES = 6
"""Lines of the message area (fixed, so the dialog keeps its size from run to run)."""
MAX_LISTED = 8
"""Files named in the "replace these files?" question (then "… and N more")."""
ERROR_COLOUR = "#e06060"


@dataclass(frozen=True)
class Refused:
    """An export that wrote nothing because it would replace files herdstudio did not write."""

    folder: Path
    files: tuple[str, ...]


class ExportDialog(QDialog):
    """Choose what to export and where; runs the export in the background."""

    def __init__(
        self,
        session: Session,
        runner: JobRunner,
        parent: QWidget | None = None,
        *,
        settings: dict[str, object] | None = None,
    ) -> None:
        super().__init__(parent)
        self.setWindowTitle("Export animation")
        self.session = session
        self.runner = runner
        self.result: ExportResult | None = None
        self.folder = QLineEdit(str(self._default_folder()))
        self.folder.setToolTip(
            "Existing files in this folder are kept; a previous export is replaced"
        )
        browse = QPushButton("Browse…")
        browse.setAutoDefault(False)  # Enter exports (when it can), never opens a file dialog
        browse.clicked.connect(self._browse)
        self.checks = {fmt: QCheckBox(FORMAT_TEXT.get(fmt, (fmt, ""))[0]) for fmt in FORMATS}
        params = session.project.parameters
        settings = settings or {}
        fps = float(settings.get("fps", params.fps))
        self.fps = _spin(*PARAMETER_RANGES["fps"], fps, " fps")  # the project's range
        self.speed = _spin(0.05, 10.0, float(settings.get("speed", 1.0)), "×")
        self.mode = choice_combo(MODES, current=settings.get("mode"))
        self.inbetween = choice_combo(INBETWEENS, current=settings.get("inbetween"))
        self.output = OutputOptions(params.match_colors, params.normalize_size)
        self.sheet = SheetOptions(session.project, settings.get("sprites"))  # type: ignore[arg-type]
        self.progress = QProgressBar()
        self.progress.setTextVisible(False)
        keep = self.progress.sizePolicy()
        keep.setRetainSizeWhenHidden(True)  # showing it never resizes the dialog
        self.progress.setSizePolicy(keep)
        self.progress.hide()
        self.message = QLabel()
        self.message.setWordWrap(True)
        self.message.setAlignment(Qt.AlignmentFlag.AlignTop | Qt.AlignmentFlag.AlignLeft)
        self.message.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.message_area = QScrollArea()  # a fixed height: a long message scrolls
        self.message_area.setWidget(self.message)
        self.message_area.setWidgetResizable(True)
        self.message_area.setFrameShape(QFrame.Shape.NoFrame)
        self.message_area.setFixedHeight(self.fontMetrics().lineSpacing() * MESSAGE_LINES + 8)
        self.buttons = QDialogButtonBox()
        self.export_button = self.buttons.addButton(
            "Export", QDialogButtonBox.ButtonRole.AcceptRole
        )
        self.open_button = self.buttons.addButton(
            "Open folder", QDialogButtonBox.ButtonRole.ActionRole
        )
        self.replace_button = self.buttons.addButton(
            "Replace", QDialogButtonBox.ButtonRole.ActionRole
        )
        self.replace_button.setAutoDefault(False)
        self.replace_button.hide()
        self.replace_button.clicked.connect(lambda: self.start(overwrite=True))
        self.close_button = self.buttons.addButton(QDialogButtonBox.StandardButton.Close)
        self.open_button.setEnabled(False)
        self.export_button.setDefault(True)
        self._build(browse)
        self.export_button.clicked.connect(self.start)
        self.open_button.clicked.connect(self._open_folder)
        self.close_button.clicked.connect(self.reject)
        runner.progress.connect(self._on_progress)
        runner.finished.connect(self._on_finished)
        runner.failed.connect(self._on_failed)
        self._check_ready()

    def _build(self, browse: QPushButton) -> None:
        where = QHBoxLayout()
        where.addWidget(self.folder, 1)
        where.addWidget(browse)
        formats = QGroupBox("Formats")
        grid = QGridLayout(formats)
        for row, fmt in enumerate(FORMATS):
            box = self.checks[fmt]
            box.setChecked(True)
            grid.addWidget(box, row, 0)
            hint = QLabel(FORMAT_TEXT.get(fmt, ("", ""))[1])
            hint.setObjectName("hint")
            grid.addWidget(hint, row, 1)
            box.toggled.connect(self._check_ready)
        timing = QGroupBox("Timing")
        form = QFormLayout(timing)
        form.addRow("Frame rate", self.fps)
        form.addRow("Speed", self.speed)
        form.addRow("Play mode", self.mode)
        form.addRow("In-betweens", self.inbetween)
        layout = QVBoxLayout(self)
        layout.addWidget(QLabel("Output folder"))
        layout.addLayout(where)
        layout.addWidget(formats)
        layout.addWidget(timing)
        columns = QHBoxLayout()
        columns.addWidget(self.output)
        columns.addWidget(self.sheet)
        layout.addLayout(columns)
        layout.addWidget(self.progress)
        layout.addWidget(self.message_area)
        layout.addWidget(self.buttons)
        self.folder.textChanged.connect(self._check_ready)

    def formats(self) -> tuple[str, ...]:
        """The formats ticked, in the core's order."""
        return tuple(fmt for fmt in FORMATS if self.checks[fmt].isChecked())

    def start(self, *, overwrite: bool = False) -> None:
        """Run the export in the background (``overwrite``: the user agreed to replace the
        files it refused to replace)."""
        out = Path(self.folder.text().strip()).expanduser()
        project = detached(self.session.project)
        options = {
            "formats": self.formats(),
            "fps": self.fps.value(),
            "speed": self.speed.value(),
            "mode": self.mode.currentData(),
            "inbetween": self.inbetween.currentData(),
            **self.output.options(),
            **self.sheet.options(),
        }

        if overwrite:
            options["overwrite"] = True

        def work(progress: Progress) -> ExportResult | Refused:
            try:
                current = is_current(project, "link")  # the BVH composes a current link only
                return export_project(
                    project, out, progress=progress, link_current=current, **options
                )
            except ExportError as error:
                if not error.files:
                    raise
                return Refused(out, error.files)

        self.result = None
        self.replace_button.hide()
        self._say(f"Exporting to {out}…")
        self.progress.setRange(0, 0)
        self.progress.show()
        self.export_button.setEnabled(False)
        self.close_button.setText("Cancel")
        self.runner.run(JOB, work, self._on_done)

    def reject(self) -> None:
        if self.runner.is_running(JOB):
            self.runner.cancel(JOB)
            self._say("Cancelling…")
            return
        super().reject()

    def _on_done(self, result: ExportResult | Refused) -> None:
        if isinstance(result, Refused):
            self._ask_replace(result)
            return
        self.result = result
        lines = [f"Wrote {len(result.files)} files to {result.folder} in {result.seconds:.1f} s."]
        lines += list(result.notes)
        if result.removed:
            lines.append(f"Removed {len(result.removed)} files of the previous export.")
        self._say("\n".join(lines))
        self.open_button.setEnabled(True)

    def _on_progress(self, name: str, done: int, total: int) -> None:
        if name == JOB and total > 0:
            self.progress.setRange(0, total)
            self.progress.setValue(done)

    def _on_finished(self, name: str) -> None:
        if name != JOB:
            return
        self.progress.hide()
        self.close_button.setText("Close")
        self._check_ready()
        if self.result is None and self.message.text().startswith(("Exporting", "Cancelling")):
            self._say("Export cancelled; nothing was changed.")

    def _on_failed(self, name: str, message: str) -> None:
        if name == JOB:
            self._show_error(f"Export failed: {message.splitlines()[0] if message else ''}")

    def _show_error(self, text: str) -> None:
        """An error, in red, in the dialog's message area."""
        self._say(text, error=True)

    def _say(self, text: str, *, error: bool = False) -> None:
        """A line in the message area: plain text, red when it is an error."""
        self.message.setTextFormat(Qt.TextFormat.PlainText)
        self.message.setStyleSheet(f"color: {ERROR_COLOUR};" if error else "")
        self.message.setText(text)

    def _ask_replace(self, refused: Refused) -> None:
        """Nothing was written: list the files the export would replace, offer Replace."""
        shown = refused.files[:MAX_LISTED]
        more = len(refused.files) - len(shown)
        items = "".join(f"<li>{html.escape(f)}</li>" for f in shown)
        items += f"<li>… and {more} more</li>" if more else ""
        self.message.setTextFormat(Qt.TextFormat.RichText)
        self.message.setStyleSheet("")
        self.message.setText(
            f"<span style='color:{ERROR_COLOUR}'>Nothing was exported: these files in "
            f"{html.escape(str(refused.folder))} were not written by herdstudio (or were "
            f"changed since):</span><ul>{items}</ul>Replace them?"
        )
        self.replace_button.setText(f"Replace {len(refused.files)} file(s)")
        self.replace_button.show()

    def _check_ready(self) -> None:
        why = self._not_ready()
        self.export_button.setEnabled(why is None and not self.runner.is_running(JOB))
        self.export_button.setToolTip(why or "Export the ticked formats into the folder")
        if why is not None and why.startswith("No motion cycle"):
            self._say(why + ".")

    def _not_ready(self) -> str | None:
        """Why Export cannot run now, or None."""
        project = self.session.project
        if not any(v in project.cycles for v in project.views):
            return "No motion cycle yet: order the snapshots on the Graph panel first (F5)"
        if not self.formats():
            return "Tick at least one format"
        if not self.folder.text().strip():
            return "Choose an output folder"
        return None

    def _browse(self) -> None:
        folder = QFileDialog.getExistingDirectory(self, "Export into", self.folder.text())
        if folder:
            self.folder.setText(folder)

    def _open_folder(self) -> None:
        if self.result is not None:
            QDesktopServices.openUrl(QUrl.fromLocalFile(os.fspath(self.result.folder)))

    def _default_folder(self) -> Path:
        folder = self.session.project.folder  # beside the project: never inside it
        if folder is None:
            return Path.home() / "herdstudio-export"
        return Path(folder).parent / f"{Path(folder).stem}-export"


def _spin(low: float, high: float, value: float, suffix: str) -> QDoubleSpinBox:
    box = QDoubleSpinBox()
    box.setRange(low, high)
    box.setDecimals(2)
    box.setValue(value)
    box.setSuffix(suffix)
    return box


class OutputOptions(QGroupBox):
    """Size and look of the exported frames: ``export_project``'s readable-output options."""

    def __init__(self, match_colors: bool, normalize_size: bool) -> None:
        super().__init__("Output")
        self.scale = _spin(0.05, 64.0, 1.0, "×")
        self.scale.setToolTip("Scale every frame (an integer with Nearest keeps pixel art crisp)")
        self.resample = QComboBox()
        for name in RESAMPLES:
            self.resample.addItem(name.capitalize(), name)
        self.min_height = QSpinBox()
        self.min_height.setRange(0, 16384)
        self.min_height.setSpecialValueText("Off")
        self.min_height.setSuffix(" px")
        self.min_height.setToolTip("Scale a small herd up so every frame is at least this tall")
        self.padding = QSpinBox()
        self.padding.setRange(0, 4096)
        self.padding.setSuffix(" px")
        self.trim = QCheckBox("Trim the frames to the animals")
        self.normalize = QCheckBox("One body size (off: keep the sizes in the photo)")
        self.normalize.setChecked(normalize_size)
        self.normalize.setToolTip(
            "Scale every frame to the cycle's median body length: a cycle is one animal's "
            "motion, and a near animal is big only because it is near"
        )
        self.match = QCheckBox("Match tone across the cycle")
        self.match.setChecked(match_colors)
        self.overwrite = QCheckBox("Replace files herdstudio did not write")
        self.overwrite.setToolTip(
            "Off: the export refuses, naming the first file in the folder it did not write"
        )
        form = QFormLayout(self)
        form.addRow("Scale", self.scale)
        form.addRow("Resampling", self.resample)
        form.addRow("Minimum height", self.min_height)
        form.addRow("Padding", self.padding)
        for box in (self.trim, self.normalize, self.match, self.overwrite):
            form.addRow(box)

    def options(self) -> dict[str, object]:
        """The keyword arguments of ``export_project`` these controls set."""
        scale = self.scale.value()
        return {
            "readable": {
                "scale": None if abs(scale - 1.0) < 1e-9 else scale,
                "resample": self.resample.currentData(),
                "min_height": self.min_height.value() or None,
                "padding": self.padding.value(),
                "trim": self.trim.isChecked(),
            },
            "match_colors": self.match.isChecked(),
            "normalize_size": self.normalize.isChecked(),
            "overwrite": self.overwrite.isChecked(),
        }

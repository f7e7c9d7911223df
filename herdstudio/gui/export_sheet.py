"""The export dialog's sprite-sheet options: packed or a grid of N columns, with a preview,
and the file-name pattern of the frames (with the names it gives, or why it is wrong).

The preview packs the sprites the playback panel already shows (at its reduced size, so
the layout is exact while the pixels are a preview) with the core's ``pack_sheet``; the
export itself builds full-size sprites with the same layout.
"""

from __future__ import annotations

from collections.abc import Mapping

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QComboBox,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QSpinBox,
)

from herdstudio.core.animate.playback import Playback
from herdstudio.core.animate.sprite_set import SpriteSet
from herdstudio.core.errors import HerdstudioError
from herdstudio.core.export.frames import file_stems, frame_paths
from herdstudio.core.export.sheet import pack_sheet
from herdstudio.core.project.model import Project
from herdstudio.gui.imaging import to_qpixmap

DEFAULT_PATTERN = "{view}_{index:02d}"
ERROR_COLOUR = "#e06060"
PREVIEW_SIDE = 220
"""The preview's longer side, in pixels."""


class SheetOptions(QGroupBox):
    """Layout (packed or grid), columns (rows follow), and a preview of the sheet."""

    def __init__(self, project: Project, sprites: Mapping[str, SpriteSet] | None) -> None:
        super().__init__("Sprite sheet")
        self.project = project
        self.sprites = dict(sprites or {})
        self.layout_box = QComboBox()
        self.layout_box.addItem("Packed (smallest sheet)", "packed")
        self.layout_box.addItem("Grid: rows × columns", "grid")
        self.columns = QSpinBox()
        self.columns.setRange(1, 64)
        self.columns.setValue(6)
        self.columns.setSuffix(" columns")
        self.rows = QLabel()
        self.pattern = QLineEdit()
        self.pattern.setPlaceholderText(DEFAULT_PATTERN)
        self.pattern.setToolTip(
            "The frame files' names: {view}, {index} (from 0) and {frame} (from 1), with an "
            "optional width such as {frame:03d}; .png is added"
        )
        self.example = QLabel()
        self.example.setObjectName("hint")
        self.preview = QLabel()
        self.preview.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.preview.setFixedSize(PREVIEW_SIDE, PREVIEW_SIDE // 2)
        self.preview.setObjectName("hint")
        self.sheet_size = (0, 0)
        """The previewed sheet's (width, height) in pixels."""
        grid_row = QHBoxLayout()
        grid_row.addWidget(self.columns)
        grid_row.addWidget(self.rows, 1)
        form = QFormLayout(self)
        form.addRow("Layout", self.layout_box)
        form.addRow("", grid_row)
        form.addRow("Preview", self.preview)
        form.addRow("Frame files", self.pattern)
        form.addRow("", self.example)
        self.layout_box.currentIndexChanged.connect(lambda _i: self.refresh())
        self.columns.valueChanged.connect(lambda _v: self.refresh())
        self.pattern.textChanged.connect(lambda _t: self._show_example())
        self.refresh()
        self._show_example()

    def options(self) -> dict[str, object]:
        """The keyword arguments of ``export_project`` these controls set."""
        grid = self.layout_box.currentData() == "grid"
        pattern = self.pattern.text().strip() or None
        return {"sheet_columns": self.columns.value() if grid else None, "frame_pattern": pattern}

    def _show_example(self) -> None:
        """The first frames' file names under the pattern, or why the pattern is wrong."""
        views = list(self.sprites) or ["side"]
        stems = file_stems(views)
        sets = self.sprites or {}
        try:
            if sets:
                paths = frame_paths(sets, stems, self.options()["frame_pattern"])  # type: ignore[arg-type]
                names = [p for view in views for p in paths[view][:2]]
            else:
                names = []
        except HerdstudioError as error:
            self.example.setStyleSheet(f"color: {ERROR_COLOUR};")
            self.example.setText(str(error))
            return
        self.example.setStyleSheet("")
        self.example.setText(", ".join(names) + (", …" if names else ""))

    def refresh(self) -> None:
        """Enable the columns for a grid and redraw the preview."""
        grid = self.layout_box.currentData() == "grid"
        self.columns.setEnabled(grid)
        try:
            playback = Playback.from_project(self.project)
            sets = {v: self.sprites[v] for v in playback.views}
        except (HerdstudioError, KeyError):
            self.rows.setText("")
            self.preview.setText("(no preview: open the Playback panel first)")
            return
        frames = max(len(s.sprites) for s in sets.values())
        rows = sum(-(-len(s.sprites) // self.columns.value()) for s in sets.values())
        self.rows.setText(f"= {rows} rows ({frames} frames a view)" if grid else "")
        sheet = pack_sheet(sets, playback, columns=self.options()["sheet_columns"])
        pixmap = to_qpixmap(sheet.image)
        self.preview.setPixmap(
            pixmap.scaled(
                self.preview.size(),
                Qt.AspectRatioMode.KeepAspectRatio,
                Qt.TransformationMode.SmoothTransformation,
            )
        )
        self.preview.setToolTip(f"The sheet: {sheet.image.shape[1]} × {sheet.image.shape[0]} px")
        self.sheet_size = (sheet.image.shape[1], sheet.image.shape[0])

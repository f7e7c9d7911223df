"""Small dialogs of the shell: keyboard help (F1) and the views' axis/template set-up."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QTextBrowser,
    QVBoxLayout,
    QWidget,
)

from herdstudio.core.errors import HerdstudioError
from herdstudio.core.pose.kinematics import Placement, skeleton_2d
from herdstudio.core.pose.render import draw_polygons, skeleton_polygons
from herdstudio.core.pose.template_json import builtin_templates, load_template
from herdstudio.core.pose.view_axes import axis_about_vertical, axis_degrees
from herdstudio.core.project.model import NAMED_AXES, ViewAxis
from herdstudio.gui.imaging import to_qpixmap
from herdstudio.gui.shortcuts import shortcuts_html

log = logging.getLogger(__name__)
PREVIEW_SIZE = 160
DEFAULT_TEMPLATES = ("quadruped",)
ANGLE = "angle about the vertical"


class HelpDialog(QDialog):
    """The keyboard shortcuts and a two-line how-to."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("herdstudio — keyboard shortcuts")
        text = QTextBrowser()
        text.setHtml(
            "<p>Cut each animal out on the <b>Cut</b> panel (drag a rectangle, refine, "
            "Enter), then order, fit and play them on the other panels.</p>" + shortcuts_html()
        )
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        layout.addWidget(text)
        layout.addWidget(buttons)
        self.resize(560, 640)


def builtin_template_names() -> list[str]:
    """Names of the built-in skeleton templates (the default one if none can be listed)."""
    try:
        names = builtin_templates()
    except HerdstudioError as error:
        log.warning("cannot list templates: %s", error)
        return list(DEFAULT_TEMPLATES)
    return [str(name) for name in names] or list(DEFAULT_TEMPLATES)


def template_preview(template: str, axis: ViewAxis, size: int = PREVIEW_SIZE) -> np.ndarray | None:
    """The template's rest pose seen along ``axis``, as a gray image; None if unavailable."""
    try:
        skeleton = load_template(template)
        polygons, _ = skeleton_polygons(skeleton, skeleton_2d(skeleton, None, axis))
    except (HerdstudioError, ValueError) as error:
        log.warning("cannot preview %s along %s: %s", template, axis, error)
        return None
    canvas = np.zeros((size, size), np.uint8)
    if len(polygons):
        low, high = polygons.reshape(-1, 2).min(axis=0), polygons.reshape(-1, 2).max(axis=0)
        scale = 0.85 * size / max(float(np.max(high - low)), 1e-9)
        centre = (low + high) / 2
        place = Placement(size / 2 - scale * centre[0], size / 2 + scale * centre[1], scale)
        draw_polygons(canvas, place.apply(polygons))
    return np.where(canvas > 0, 210, 38).astype(np.uint8)


class AxisEditor(QGroupBox):
    """One view's axis (named, an angle about the vertical or a direction) and template.

    The preview shows the template's rest pose seen along the axis as it is set.
    """

    def __init__(self, title: str, templates: list[str], parent: QWidget | None = None) -> None:
        super().__init__(title, parent)
        self.axis_box = QComboBox()
        self.axis_box.addItems([*NAMED_AXES, ANGLE, "custom"])
        self.degrees = QDoubleSpinBox()
        self.degrees.setRange(-180.0, 180.0)
        self.degrees.setSingleStep(5.0)
        self.degrees.setDecimals(1)
        self.degrees.setSuffix("°")
        self.degrees.setWrapping(True)
        self.degrees.setValue(45.0)
        self.degrees.setToolTip("0 side, 90 front, -90 rear; 45 a front three-quarter view")
        self.degrees.valueChanged.connect(self._update)
        self.vector = [QDoubleSpinBox() for _ in range(3)]
        for spin, value in zip(self.vector, (1.0, 0.0, 0.0), strict=True):
            spin.setRange(-1.0, 1.0)
            spin.setSingleStep(0.1)
            spin.setValue(value)
            spin.valueChanged.connect(self._update)
        self.template_box = QComboBox()
        self.template_box.addItems(templates)
        self.preview = QLabel()
        self.preview.setFixedSize(PREVIEW_SIZE, PREVIEW_SIZE)
        self.preview.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.preview.setObjectName("preview")
        vector_row = QHBoxLayout()
        for spin in self.vector:
            vector_row.addWidget(spin)
        form = QFormLayout()
        form.addRow("Seen from", self.axis_box)
        form.addRow("Angle from the side", self.degrees)
        form.addRow("Direction (x, y, z)", vector_row)
        form.addRow("Template", self.template_box)
        layout = QHBoxLayout(self)
        layout.addLayout(form, 1)
        layout.addWidget(self.preview)
        self.axis_box.currentTextChanged.connect(self._update)
        self.template_box.currentTextChanged.connect(self._update)
        self._update()

    def axis(self) -> ViewAxis:
        name = self.axis_box.currentText()
        if name == ANGLE:
            return axis_about_vertical(self.degrees.value())
        if name != "custom":
            return name
        return tuple(float(spin.value()) for spin in self.vector)  # type: ignore[return-value]

    def set_axis(self, axis: ViewAxis) -> None:
        if isinstance(axis, str):
            self.axis_box.setCurrentText(axis)
            return
        degrees = axis_degrees(axis)
        if degrees is not None:
            self.degrees.setValue(round(degrees, 1))
            self.axis_box.setCurrentText(ANGLE)
            return
        self.axis_box.setCurrentText("custom")
        for spin, value in zip(self.vector, axis, strict=True):
            spin.setValue(float(value))

    def template(self) -> str:
        return self.template_box.currentText()

    def _update(self) -> None:
        custom = self.axis_box.currentText() == "custom"
        for spin in self.vector:
            spin.setEnabled(custom)
        self.degrees.setEnabled(self.axis_box.currentText() == ANGLE)
        image = template_preview(self.template(), self.axis())
        if image is None:
            self.preview.setText("no preview")
        else:
            self.preview.setPixmap(to_qpixmap(image))


class ViewsDialog(QDialog):
    """Set each photo's view axis and template (for a new project or the open one)."""

    def __init__(
        self,
        photos: list[str],
        parent: QWidget | None = None,
        *,
        axes: list[ViewAxis] | None = None,
        templates: list[str] | None = None,
    ) -> None:
        super().__init__(parent)
        self.setWindowTitle("Views")
        names = builtin_template_names()
        layout = QVBoxLayout(self)
        layout.addWidget(QLabel("How was each photo taken, and which skeleton fits the animals?"))
        self.editors: list[AxisEditor] = []
        for i, photo in enumerate(photos):
            editor = AxisEditor(Path(photo).name, names)
            default_axis = ("side", "top")[min(i, 1)]
            editor.set_axis(axes[i] if axes else default_axis)
            if templates and templates[i] in names:
                editor.template_box.setCurrentText(templates[i])
            self.editors.append(editor)
            layout.addWidget(editor)
        buttons = QDialogButtonBox(
            QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel
        )
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        layout.addWidget(buttons)

    def axes(self) -> list[ViewAxis]:
        return [editor.axis() for editor in self.editors]

    def templates(self) -> list[str]:
        return [editor.template() for editor in self.editors]

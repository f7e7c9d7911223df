"""The Views dialog takes an angle about the vertical and previews the template along it."""

from __future__ import annotations

import numpy as np
import pytest

from herdstudio.gui import dialogs


def preview_pixels(editor) -> int:
    image = editor.preview.pixmap().toImage()
    return sum(
        image.pixelColor(x, y).red() > 100
        for x in range(0, image.width(), 2)
        for y in range(0, image.height(), 2)
    )


def test_an_angle_about_the_vertical_sets_the_axis_and_the_preview(qtbot):
    dialog = dialogs.ViewsDialog(["a.jpg", "b.jpg"], templates=["quadruped", "quadruped"])
    qtbot.addWidget(dialog)
    editor = dialog.editors[0]
    editor.axis_box.setCurrentText(dialogs.ANGLE)
    assert editor.degrees.isEnabled() and not editor.vector[0].isEnabled()
    side = preview_pixels(editor)
    editor.degrees.setValue(90.0)  # seen from in front: the body is foreshortened
    assert np.allclose(editor.axis(), (1.0, 0.0, 0.0), atol=1e-9)
    assert preview_pixels(editor) < side
    editor.degrees.setValue(-45.0)
    assert dialog.axes()[0] == pytest.approx((-(0.5**0.5), 0.0, 0.5**0.5))


def test_a_stored_horizontal_vector_opens_as_its_angle(qtbot):
    dialog = dialogs.ViewsDialog(["a.jpg"], axes=[(0.5, 0.0, 0.5)])
    qtbot.addWidget(dialog)
    editor = dialog.editors[0]
    assert editor.axis_box.currentText() == dialogs.ANGLE
    assert editor.degrees.value() == pytest.approx(45.0)
    tilted = dialogs.ViewsDialog(["a.jpg"], axes=[(0.0, 1.0, 1.0)])
    qtbot.addWidget(tilted)
    assert tilted.editors[0].axis_box.currentText() == "custom"

"""The cut engine setting in the cut panel: GrabCut by default, a SAM model chosen in its
dialog (a wrong model is one line and changes nothing), kept in QSettings for the next
panel, and the cut then made by the model (test-built ONNX files, nothing downloaded)."""

from __future__ import annotations

import numpy as np
import pytest
from factories.shell_helpers import drag, line, one_view_project, shown_cut_panel, write_photo
from PySide6.QtCore import QSettings

from herdstudio.core.cut.engine import SamEngine
from herdstudio.gui.cut.engine_setting import ENGINE_KEY, MODEL_KEY
from herdstudio.gui.session import Session

sam_synth = pytest.importorskip("factories.sam_synth")


@pytest.fixture
def settings_file(tmp_path, monkeypatch):
    path = tmp_path / "settings.ini"
    monkeypatch.setenv("HERDSTUDIO_SETTINGS", str(path))
    return path


def _panel(qtbot, tmp_path):
    image, labels = sam_synth.bright_pair()
    tmp_path.mkdir(parents=True, exist_ok=True)
    photo = write_photo(tmp_path / "pair.png", image)
    panel, runner = shown_cut_panel(qtbot, Session(one_view_project(photo)))
    return panel, runner, labels


def _choose(qtbot, panel, name: str, model: str):
    panel.engine_setting.click()
    dialog = panel.engine_setting.dialog
    qtbot.waitUntil(dialog.isVisible, timeout=5000)
    dialog.engine_box.setCurrentIndex(dialog.engine_box.findData(name))
    dialog.model_edit.setText(model)
    dialog.buttons.button(dialog.buttons.StandardButton.Ok).click()
    return dialog


def test_choosing_a_sam_model_cuts_with_it_and_is_kept_for_the_next_panel(
    qtbot, tmp_path, settings_file
):
    panel, runner, labels = _panel(qtbot, tmp_path)
    assert panel.engine_setting.text() == "Engine: GrabCut" and panel.controller.engine is None

    dialog = _choose(qtbot, panel, "sam", str(tmp_path / "nowhere"))
    assert dialog.isVisible() and "\n" not in dialog.error.text() and dialog.error.text()
    assert panel.controller.engine is None  # nothing changed
    assert QSettings(str(settings_file), QSettings.Format.IniFormat).value(ENGINE_KEY) is None
    dialog.reject()

    folder = sam_synth.write_models(tmp_path / "sam")
    dialog = _choose(qtbot, panel, "sam", str(folder))
    assert not dialog.isVisible()
    assert isinstance(panel.controller.engine, SamEngine)
    assert panel.engine_setting.text() == "Engine: SAM"
    assert "Cut engine: SAM" in panel.status.text()
    saved = QSettings(str(settings_file), QSettings.Format.IniFormat)
    assert saved.value(ENGINE_KEY) == "sam" and saved.value(MODEL_KEY) == str(folder)

    seen = []
    decoder = panel.controller.engine.model.decoder
    run = decoder.run
    decoder.run = lambda names, feeds: seen.append(feeds) or run(names, feeds)
    panel.set_tool("rect")
    with qtbot.waitSignal(panel.controller.cut_finished, timeout=10000):
        drag(panel.canvas, line((20, 25), (125, 97)))
    draft = panel.controller.draft
    mask = np.zeros(labels.shape, bool)
    x, y, w, h = draft.bbox
    mask[y : y + h, x : x + w] = draft.mask
    assert seen and (mask & (labels == 1)).sum() / (mask | (labels == 1)).sum() > 0.9
    runner.wait(5000)

    again, runner2, _ = _panel(qtbot, tmp_path / "second")  # loaded by its first cut
    assert again.controller.engine is not None and again.engine_setting.text() == "Engine: SAM"
    again.set_tool("rect")
    with qtbot.waitSignal(again.controller.cut_finished, timeout=10000):
        drag(again.canvas, line((20, 25), (125, 97)))
    assert again.controller.draft.has_mask
    dialog = _choose(qtbot, again, "grabcut", "")
    assert again.controller.engine is None and again.engine_setting.text() == "Engine: GrabCut"
    runner2.wait(5000)


def test_a_saved_model_that_no_longer_loads_falls_back_to_grabcut(qtbot, tmp_path, settings_file):
    saved = QSettings(str(settings_file), QSettings.Format.IniFormat)
    saved.setValue(ENGINE_KEY, "sam")
    saved.setValue(MODEL_KEY, str(tmp_path / "gone"))
    saved.sync()
    panel, runner, _ = _panel(qtbot, tmp_path)
    assert panel.controller.engine is None and panel.engine_setting.text() == "Engine: GrabCut"
    assert "did not load" in panel.engine_setting.toolTip()
    runner.wait(5000)

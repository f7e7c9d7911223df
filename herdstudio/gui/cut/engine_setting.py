"""The cut engine setting: herd-aware GrabCut (the default) or a SAM-family ONNX model.

A button on the cut panel's tool bar ("Engine: GrabCut") opens a small dialog: the engine
and, for SAM, the folder (or encoder file) of the model the user has, as
``herdstudio cut --engine sam --model PATH`` takes it. The choice is kept in QSettings
(``cut/engine``, ``cut/model``) and applied again when the panel opens: its files are
checked then (a model that is gone falls back to GrabCut and says why) and it is loaded
by the first cut, in the cut's worker, so opening the panel never waits for a model. OK
in the dialog loads the model at once, to say at once whether it works. The controller's
``engine`` is None for GrabCut (the herd cut with its retake path), else a SAM engine.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from PySide6.QtCore import QSettings, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QToolButton,
    QWidget,
)

from herdstudio.core.cut.engine import load_engine
from herdstudio.core.cut.sam_model import model_files
from herdstudio.core.errors import HerdstudioError
from herdstudio.gui.settings import make_settings

ENGINE_KEY = "cut/engine"
MODEL_KEY = "cut/model"
TITLES = {"grabcut": "GrabCut (herd-aware)", "sam": "SAM (an ONNX model you have)"}


def saved_choice(settings: QSettings) -> tuple[str, str]:
    """The engine name and model path kept in ``settings`` (GrabCut when none or unknown)."""
    name = str(settings.value(ENGINE_KEY, "grabcut") or "grabcut")
    return (name if name in TITLES else "grabcut"), str(settings.value(MODEL_KEY, "") or "")


def open_engine(name: str, model: str) -> Any:
    """The engine to cut with: None for GrabCut, else the loaded model; raises
    ``HerdstudioError`` with a one-line message (a missing or wrong model file)."""
    if name == "grabcut":
        return None
    return load_engine(name, model or None)


class SavedSam:
    """The saved SAM model, loaded by its first cut (in the cut's worker thread)."""

    def __init__(self, model: str) -> None:
        model_files(Path(model))  # gone: a one-line InputFileError now, not at the cut
        self.model, self._engine = model, None

    def cut(self, *args: Any, **kwargs: Any) -> Any:
        """``SamEngine.cut`` of the model, loading it first when not loaded yet."""
        if self._engine is None:
            self._engine = load_engine("sam", self.model)
        return self._engine.cut(*args, **kwargs)


class EngineDialog(QDialog):
    """Choose the engine and the model; OK loads the model first and stays open on error."""

    def __init__(self, settings: QSettings, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Cut engine")
        self.settings, self.engine = settings, None
        name, model = saved_choice(settings)
        self.engine_box = QComboBox()
        for key, title in TITLES.items():
            self.engine_box.addItem(title, key)
        self.engine_box.setCurrentIndex(list(TITLES).index(name))
        self.model_edit = QLineEdit(model)
        self.model_edit.setPlaceholderText("folder of the SAM encoder and decoder (.onnx)")
        browse = QPushButton("Browse…")
        browse.clicked.connect(self._browse)
        row = QHBoxLayout()
        row.addWidget(self.model_edit, 1)
        row.addWidget(browse)
        self.error = QLabel()
        self.error.setObjectName("hint")
        self.error.setWordWrap(True)
        note = QLabel(
            "SAM needs 'pip install herdstudio[sam]' and a model exported to ONNX (SAM, "
            "MobileSAM, EfficientSAM); its accuracy on herds was not measured here."
        )
        note.setWordWrap(True)
        self.buttons = QDialogButtonBox(
            QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel
        )
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)
        form = QFormLayout(self)
        form.addRow("Engine", self.engine_box)
        form.addRow("Model", row)
        form.addRow(note)
        form.addRow(self.error)
        form.addRow(self.buttons)
        self.engine_box.currentIndexChanged.connect(self._update)
        self._update()

    @property
    def choice(self) -> tuple[str, str]:
        return str(self.engine_box.currentData()), self.model_edit.text().strip()

    def _update(self, *_: object) -> None:
        self.model_edit.setEnabled(self.choice[0] == "sam")
        self.error.clear()

    def _browse(self) -> None:
        folder = QFileDialog.getExistingDirectory(self, "SAM model folder", self.choice[1])
        if folder:
            self.model_edit.setText(folder)

    def accept(self) -> None:
        """Load the chosen engine; on success keep the choice, else say why and stay."""
        name, model = self.choice
        try:
            self.engine = open_engine(name, model)
        except HerdstudioError as error:
            self.error.setText(str(error))
            return
        self.settings.setValue(ENGINE_KEY, name)
        self.settings.setValue(MODEL_KEY, model)
        self.settings.sync()
        super().accept()


class EngineSetting(QToolButton):
    """The tool bar button showing the engine; sets ``controller.engine``; ``message``
    carries a status line (the engine chosen, or why a saved model did not load)."""

    message = Signal(str)

    def __init__(
        self,
        controller: Any,
        parent: QWidget | None = None,
        settings: Callable[[], QSettings] = make_settings,
    ) -> None:
        super().__init__(parent)
        self.controller, self._settings = controller, settings
        self.setToolTip("The cut engine: herd-aware GrabCut, or a SAM model you have")
        self.clicked.connect(self.choose)
        self.dialog: EngineDialog | None = None
        name, model = saved_choice(self._settings())
        try:
            controller.engine = None if name == "grabcut" else SavedSam(model)
        except HerdstudioError as error:
            controller.engine = None
            self.setToolTip(f"The saved SAM model did not load ({error}); cutting with GrabCut")
        self._show()

    def _show(self) -> None:
        self.setText("Engine: " + ("GrabCut" if self.controller.engine is None else "SAM"))

    def choose(self) -> None:
        """Open the dialog (window-modal); OK applies the engine it loaded."""
        self.dialog = EngineDialog(self._settings(), self.window())
        self.dialog.accepted.connect(self._chosen)
        self.dialog.open()

    def _chosen(self) -> None:
        dialog = self.dialog
        if dialog is None:
            return
        self.controller.engine = dialog.engine
        name, model = dialog.choice
        self._show()
        if name == "grabcut":
            self.message.emit("Cut engine: herd-aware GrabCut.")
        else:
            self.message.emit(
                f"Cut engine: SAM ({model}); strokes become point prompts, accepted animals "
                "stay background. 'Cut all boxes' still cuts with GrabCut."
            )

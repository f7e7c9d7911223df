"""The ordering parameters as a form: every change is an undoable edit of ``Parameters``.

Widgets show ``session.project.parameters`` and are refreshed from it (with their signals
blocked, so a refresh never echoes back as an edit). A run of changes to one field, such
as holding a spin box arrow, merges into one undo step.
"""

from __future__ import annotations

import dataclasses

from PySide6.QtWidgets import QComboBox, QDoubleSpinBox, QFormLayout, QSpinBox, QWidget

from herdstudio.core.project.model import PARAMETER_CHOICES, PARAMETER_RANGES, Parameters
from herdstudio.gui.forms import choice_combo
from herdstudio.gui.session import Session

LABELS = {
    "auto": "Auto",
    "half": "Half (back and forth)",
    "full": "Full (loop)",
    "default": "Default (exact when small)",
    "local": "Local search",
    "exhaustive": "Exhaustive (small sets)",
    "annealing-xu": "Annealing (Xu et al.)",
    "random": "Random search (report)",
}
"""Menu text of each choice, in menu order (a choice without one shows its value)."""
SPIN_MAX = 2**31 - 1
"""A QSpinBox holds 32-bit integers: a larger seed is shown clamped."""


def choices(name: str) -> tuple[tuple[str, str], ...]:
    """(value, text) of each value ``PARAMETER_CHOICES[name]`` allows, in menu order."""
    values = PARAMETER_CHOICES[name]
    ordered = [v for v in LABELS if v in values] + [v for v in values if v not in LABELS]
    return tuple((v, LABELS.get(v, v)) for v in ordered)


def bounds(name: str) -> tuple[float, float]:
    """The spin box range of a numeric parameter (``PARAMETER_RANGES``, within Qt's ints)."""
    low, high = PARAMETER_RANGES[name]
    return low, min(high, SPIN_MAX)


CYCLE_CHOICES = choices("cycle")
OPTIMIZER_CHOICES = choices("optimizer")


class OrderingForm(QWidget):
    """lambda1, lambda2, c, cycle type, optimizer, seed and number of contour points."""

    FIELDS = ("lambda1", "lambda2", "outlier_c", "cycle", "optimizer", "seed", "points")

    def __init__(self, session: Session, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.session = session
        self._merge_ids: dict[str, int] = {}  # one per field: its nudges merge
        self.lambda1 = self._double(*bounds("lambda1"), 0.1, "Weight of uneven steps (Cu)")
        self.lambda2 = self._double(*bounds("lambda2"), 0.1, "Weight of poor coverage (1 - Cd)")
        self.outlier_c = self._double(
            *bounds("outlier_c"), 0.1, "Outlier threshold: mean + c x std"
        )
        self.cycle = choice_combo(CYCLE_CHOICES, "Half: open path played back and forth")
        self.optimizer = choice_combo(OPTIMIZER_CHOICES, "How the motion path is searched")
        self.seed = self._int(*bounds("seed"), "Random seed (the same seed, the same cycle)")
        self.points = self._int(*bounds("points"), "Contour points per silhouette")
        form = QFormLayout(self)
        form.setContentsMargins(0, 0, 0, 0)
        form.addRow("λ1 (evenness)", self.lambda1)
        form.addRow("λ2 (coverage)", self.lambda2)
        form.addRow("Outlier c", self.outlier_c)
        form.addRow("Cycle", self.cycle)
        form.addRow("Optimizer", self.optimizer)
        form.addRow("Seed", self.seed)
        form.addRow("Points", self.points)
        for name in self.FIELDS:
            self._connect(name)
        session.changed.connect(self._on_changed)
        session.project_replaced.connect(self.refresh)
        self.refresh()

    def refresh(self) -> None:
        """Show the project's parameters."""
        params = self.session.project.parameters
        for name in self.FIELDS:
            widget = getattr(self, name)
            widget.blockSignals(True)
            value = getattr(params, name)
            if isinstance(widget, QComboBox):
                index = widget.findData(value)
                if index < 0:
                    widget.addItem(str(value), value)
                    index = widget.count() - 1
                widget.setCurrentIndex(index)
            else:
                widget.setValue(value)
            widget.blockSignals(False)

    def _set(self, name: str, value: object) -> None:
        params: Parameters = self.session.project.parameters
        if getattr(params, name) == value:
            return
        label = self.layout().labelForField(getattr(self, name)).text()
        self.session.edit(
            f"Set {label} to {value}",
            [("parameters", "", dataclasses.replace(params, **{name: value}))],
            merge_id=self._merge_ids.setdefault(name, self.session.merge_id()),
        )

    def _connect(self, name: str) -> None:
        widget = getattr(self, name)
        if isinstance(widget, QComboBox):
            widget.currentIndexChanged.connect(
                lambda _i, w=widget: self._set(name, w.currentData())
            )
        else:
            widget.valueChanged.connect(lambda value: self._set(name, value))

    def _on_changed(self, field: str, _key: str) -> None:
        if field == "parameters":
            self.refresh()

    @staticmethod
    def _double(low: float, high: float, step: float, tip: str) -> QDoubleSpinBox:
        box = QDoubleSpinBox()
        box.setRange(low, high)
        box.setSingleStep(step)
        box.setDecimals(2)
        box.setToolTip(tip)
        return box

    @staticmethod
    def _int(low: int, high: int, tip: str) -> QSpinBox:
        box = QSpinBox()
        box.setRange(low, high)
        box.setToolTip(tip)
        return box

"""The selected joint's properties: name, parent, rest offset, bone width, limits, mirror.

The form shows a joint and reports what the user changed (``changed(name, field,
value)``); the template editor turns that into a template edit. Refreshes block the
widgets' signals so that showing a joint never reads as an edit.
"""

from __future__ import annotations

from PySide6.QtCore import Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDoubleSpinBox,
    QFormLayout,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QWidget,
)

from herdstudio.core.pose.skeleton import LIMIT_LOWER, LIMIT_UPPER, LIMIT_VIEWS, Joint, Template

NO_MIRROR = "(none)"
BAD_ENTRY = "QDoubleSpinBox { border: 1px solid #e06060; }"


class JointForm(QWidget):
    """Edits one joint; emits ``changed(joint, field, value)``."""

    changed = Signal(str, str, object)
    refused = Signal(str)
    """Why the form did not turn an entry into an edit (e.g. a lower limit above the upper)."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.joint: Joint | None = None
        self.name = QLineEdit()
        self.parent_box = QComboBox()
        self.offset = [_spin(-100, 100, 3) for _ in range(3)]
        self.width = _spin(0, 100, 3)
        self.auto_width = QCheckBox("auto")
        self.auto_width.setToolTip("width_factor × length^1.5 (the template default)")
        self.limit_on = {v: QCheckBox(v) for v in LIMIT_VIEWS}
        self.limit_lo = {v: _spin(*LIMIT_LOWER, 1) for v in LIMIT_VIEWS}  # the model's ranges
        self.limit_hi = {v: _spin(*LIMIT_UPPER, 1) for v in LIMIT_VIEWS}
        for view in LIMIT_VIEWS:
            self.limit_lo[view].setToolTip(
                f"Lowest {view}-view angle, {LIMIT_LOWER[0]:g}° to {LIMIT_LOWER[1]:g}°"
            )
            self.limit_hi[view].setToolTip(
                f"Highest {view}-view angle, {LIMIT_UPPER[0]:g}° to {LIMIT_UPPER[1]:g}°"
            )
        self.mirror = QComboBox()
        self._build()
        self._connect()
        self.setEnabled(False)

    def _build(self) -> None:
        offset_row = QHBoxLayout()
        for axis, box in zip("xyz", self.offset, strict=True):
            offset_row.addWidget(QLabel(axis))
            offset_row.addWidget(box)
        width_row = QHBoxLayout()
        width_row.addWidget(self.width)
        width_row.addWidget(self.auto_width)
        limits = QGridLayout()
        for row, view in enumerate(LIMIT_VIEWS):
            limits.addWidget(self.limit_on[view], row, 0)
            limits.addWidget(self.limit_lo[view], row, 1)
            limits.addWidget(self.limit_hi[view], row, 2)
        form = QFormLayout(self)
        form.setContentsMargins(0, 0, 0, 0)
        form.addRow("Name", self.name)
        form.addRow("Parent", self.parent_box)
        form.addRow("Rest offset", offset_row)
        form.addRow("Bone width", width_row)
        form.addRow("Limits (°)", limits)
        form.addRow("Mirror of", self.mirror)

    def _connect(self) -> None:
        self.name.editingFinished.connect(lambda: self._emit("name", self.name.text().strip()))
        self.parent_box.activated.connect(
            lambda _i: self._emit("parent", self.parent_box.currentText())
        )
        for box in self.offset:
            box.editingFinished.connect(
                lambda: self._emit("offset", tuple(b.value() for b in self.offset))
            )
        self.width.editingFinished.connect(self._emit_width)
        self.auto_width.toggled.connect(lambda _on: self._emit_width())
        for view in LIMIT_VIEWS:
            self.limit_on[view].toggled.connect(lambda _on: self._emit_limits())
            self.limit_lo[view].editingFinished.connect(self._emit_limits)
            self.limit_hi[view].editingFinished.connect(self._emit_limits)
        self.mirror.activated.connect(lambda _i: self._emit_mirror())

    def show_joint(self, template: Template | None, name: str | None) -> None:
        """Show a joint of ``template`` (or nothing)."""
        widgets = [self.name, self.parent_box, *self.offset, self.width, self.auto_width]
        widgets += [*self.limit_on.values(), *self.limit_lo.values(), *self.limit_hi.values()]
        widgets.append(self.mirror)
        for widget in widgets:
            widget.blockSignals(True)
        try:
            self._fill(template, name)
        finally:
            for widget in widgets:
                widget.blockSignals(False)

    def _fill(self, template: Template | None, name: str | None) -> None:
        if template is None or name is None or name not in template.names:
            self.joint = None
            self.setEnabled(False)
            return
        joint = template.joints[template.index(name)]
        self.joint = joint
        self.setEnabled(True)
        is_root = joint.parent is None
        self.name.setText(joint.name)
        self.parent_box.clear()
        below = _subtree(template, name)
        self.parent_box.addItems([n for n in template.names if n not in below])
        self.parent_box.setCurrentText(joint.parent or "")
        self.parent_box.setEnabled(not is_root)
        for box, value in zip(self.offset, joint.offset, strict=True):
            box.setValue(value)
            box.setEnabled(not is_root)
        index = template.index(name)
        self.width.setValue(float(template.widths[index]))
        self.auto_width.setChecked(joint.width is None)
        self.width.setEnabled(not is_root and joint.width is not None)
        self.auto_width.setEnabled(not is_root)
        for view in LIMIT_VIEWS:
            limited = view in joint.limits
            lo, hi = joint.limits.get(view, (LIMIT_LOWER[0], LIMIT_UPPER[1]))
            self.limit_on[view].setChecked(limited)
            self.limit_lo[view].setValue(lo)
            self.limit_hi[view].setValue(hi)
            self.limit_lo[view].setEnabled(limited)
            self.limit_hi[view].setEnabled(limited)
            self.limit_lo[view].setStyleSheet("")
            self.limit_hi[view].setStyleSheet("")
        self.mirror.clear()
        self.mirror.addItems([NO_MIRROR, *[n for n in template.names if n != name]])
        self.mirror.setCurrentText(joint.mirror or NO_MIRROR)

    def _emit(self, field: str, value: object) -> None:
        if self.joint is not None:
            self.changed.emit(self.joint.name, field, value)

    def _emit_width(self) -> None:
        self.width.setEnabled(not self.auto_width.isChecked())
        self._emit("width", None if self.auto_width.isChecked() else self.width.value())

    def _emit_limits(self) -> None:
        """Report the limits, unless a lower one is above its upper (then say so, in red)."""
        limits, wrong = {}, []
        for view in LIMIT_VIEWS:
            on = self.limit_on[view].isChecked()
            lo, hi = self.limit_lo[view], self.limit_hi[view]
            lo.setEnabled(on)
            hi.setEnabled(on)
            bad = on and lo.value() > hi.value()
            for box in (lo, hi):
                box.setStyleSheet(BAD_ENTRY if bad else "")
            if bad:
                wrong.append(f"{view}: {lo.value():g}° > {hi.value():g}°")
            elif on:
                limits[view] = (lo.value(), hi.value())
        if wrong:
            self.refused.emit(
                f"The lower limit must not exceed the upper ({'; '.join(wrong)}); nothing changed."
            )
            return
        self._emit("limits", limits)

    def _emit_mirror(self) -> None:
        text = self.mirror.currentText()
        self._emit("mirror", None if text == NO_MIRROR else text)


def _subtree(template: Template, name: str) -> set[str]:
    """A joint and everything below it (not allowed as its new parent)."""
    out, stack = set(), [name]
    while stack:
        current = stack.pop()
        out.add(current)
        stack.extend(template.children(current))
    return out


def _spin(low: float, high: float, decimals: int) -> QDoubleSpinBox:
    box = QDoubleSpinBox()
    box.setRange(low, high)
    box.setDecimals(decimals)
    box.setSingleStep(10 ** -(decimals - 1) if decimals > 1 else 5)
    return box

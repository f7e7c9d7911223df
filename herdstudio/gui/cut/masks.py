"""How the cut panel draws the accepted masks: opacity, outline only, hide and show.

As in CVAT and labelme, the masks can be made fainter (or stronger), drawn as outlines
only, and hidden one by one (V hides or shows the selected snapshots; Show all brings
every one back). Display only: nothing here is a project edit.
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QCheckBox, QHBoxLayout, QLabel, QSlider, QToolButton, QWidget

from herdstudio.gui.cut.overlays import CutOverlays


class MaskControls(QWidget):
    """Opacity slider, "Outline" box, Hide/Show (V) and Show all; ``changed`` to redraw."""

    changed = Signal()

    def __init__(
        self,
        overlays: CutOverlays,
        selection: Callable[[], set[str]],
        parent: QWidget | None = None,
    ) -> None:
        super().__init__(parent)
        self.overlays = overlays
        self.selection = selection
        self.opacity = QSlider(Qt.Orientation.Horizontal)
        self.opacity.setRange(10, 100)
        self.opacity.setValue(round(overlays.opacity * 100))
        self.opacity.setFixedWidth(90)
        self.opacity.setToolTip("Mask opacity")
        self.opacity.valueChanged.connect(self._on_opacity)
        self.outline = QCheckBox("Outline")
        self.outline.setToolTip("Draw the masks as outlines only")
        self.outline.toggled.connect(self._on_outline)
        self.hide_action = QAction("Hide", self)
        self.hide_action.setShortcut(QKeySequence("V"))
        self.hide_action.setShortcutContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
        self.hide_action.setToolTip("Hide or show the selected snapshots' masks (V)")
        self.hide_action.triggered.connect(self.toggle_selected)
        self.show_all = QToolButton()
        self.show_all.setText("Show all")
        self.show_all.setAutoRaise(True)
        self.show_all.setToolTip("Show every hidden mask again")
        self.show_all.clicked.connect(self.show_every)
        hide = QToolButton()
        hide.setDefaultAction(self.hide_action)
        hide.setAutoRaise(True)
        row = QHBoxLayout(self)
        row.setContentsMargins(0, 0, 0, 0)
        row.setSpacing(3)
        for widget in (QLabel("Masks"), self.opacity, self.outline, hide, self.show_all):
            row.addWidget(widget)
        self._update()

    def _on_opacity(self, value: int) -> None:
        self.overlays.opacity = value / 100
        self.changed.emit()

    def _on_outline(self, on: bool) -> None:
        self.overlays.outline_only = bool(on)
        self.changed.emit()

    def toggle_selected(self) -> None:
        """Hide the selected snapshots' masks, or show them if all are hidden already."""
        chosen = self.selection()
        if not chosen:
            return
        hidden = self.overlays.hidden_ids
        if chosen <= hidden:
            hidden -= chosen
        else:
            hidden |= chosen
        self._update()
        self.changed.emit()

    def show_every(self) -> None:
        self.overlays.hidden_ids.clear()
        self._update()
        self.changed.emit()

    def _update(self) -> None:
        count = len(self.overlays.hidden_ids)
        self.show_all.setEnabled(count > 0)
        self.show_all.setText(f"Show all ({count})" if count else "Show all")

"""The playback panel's controls: transport (play, scrub, time), frame hold, options, view angle.

Widgets only: the playback panel connects them to its clock and its playback model.
"""

from __future__ import annotations

from PySide6.QtCore import QEvent, QObject, Qt
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDoubleSpinBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSlider,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from herdstudio.core.project.holds import HOLD_RANGE
from herdstudio.gui.forms import choice_combo

SCRUB_STEPS = 1000
MODES = (("auto", "Auto"), ("loop", "Loop"), ("pingpong", "Ping-pong"))
INBETWEENS = (("none", "None"), ("dissolve", "Cross-dissolve"), ("morph", "Morph"))
ZOOMS = ((0, "Fit"), (1, "1×"), (2, "2×"), (3, "3×"), (4, "4×"), (6, "6×"), (8, "8×"))


class PlaybackControls(QWidget):
    """Play/pause, scrub bar, time, speed, loop mode, in-betweens, skeleton, view angle."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.play_button = QPushButton("Play")
        self.play_button.setCheckable(True)
        self.play_button.setToolTip("Play / pause (Space); ← → step a frame, Home rewinds")
        self.scrub = QSlider(Qt.Orientation.Horizontal)
        self.scrub.setRange(0, SCRUB_STEPS - 1)
        self.scrub.setToolTip("Drag to scrub through the cycle")
        self.time_label = QLabel("0.00 s")
        self.speed = QDoubleSpinBox()
        self.speed.setRange(0.05, 8.0)
        self.speed.setSingleStep(0.25)
        self.speed.setValue(1.0)
        self.speed.setSuffix("×")
        self.speed.setToolTip("Playback speed")
        self.speed.setFocusPolicy(Qt.FocusPolicy.ClickFocus)
        self._keys_through = ShortcutsThrough(self.speed)
        self.speed.lineEdit().returnPressed.connect(self.play_button.setFocus)
        self.mode = choice_combo(MODES, "Loop a full cycle; play a half cycle back and forth")
        self.inbetween = choice_combo(INBETWEENS, "What to show between two frames")
        self.overlay = QCheckBox("Skeleton")
        self.overlay.setToolTip("Draw the fitted skeleton over the sprites")
        self.onion = QCheckBox("Onion skin")
        self.onion.setToolTip("Show the previous and next frames faintly behind this one (O)")
        self.onion.setShortcut("O")
        self.onion_range = QSpinBox()
        self.onion_range.setRange(1, 3)
        self.onion_range.setValue(1)
        self.onion_range.setPrefix("±")
        self.onion_range.setFocusPolicy(Qt.FocusPolicy.ClickFocus)
        self.onion_range.setToolTip("Onion skin: how many frames before and after to show")
        self.zoom = choice_combo(
            ZOOMS, "Zoom: fit, or whole pixels (nearest neighbour) as in Aseprite"
        )
        self.angle = QSlider(Qt.Orientation.Horizontal)
        self.angle.setRange(0, 90)
        self.angle.setToolTip("Viewing direction between the first view's axis and the second's")
        self.angle_label = QLabel("0°")
        self.angle_label.setMinimumWidth(36)
        self._build_hold()
        transport = QHBoxLayout()
        transport.addWidget(self.play_button)
        transport.addWidget(self.scrub, 1)
        transport.addWidget(self.time_label)
        transport.addLayout(self.hold_row())
        options = QHBoxLayout()
        for text, widget in (("Speed", self.speed), ("Mode", self.mode)):
            options.addWidget(QLabel(text))
            options.addWidget(widget)
        options.addWidget(QLabel("In-betweens"))
        options.addWidget(self.inbetween)
        options.addWidget(self.overlay)
        options.addWidget(self.onion)
        options.addWidget(self.onion_range)
        options.addWidget(QLabel("Zoom"))
        options.addWidget(self.zoom)
        options.addStretch(1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addLayout(transport)
        layout.addLayout(options)

    def angle_row(self) -> QHBoxLayout:
        """The view-angle slider with its label (placed under the 2.5D view)."""
        row = QHBoxLayout()
        row.addWidget(QLabel("View angle"))
        row.addWidget(self.angle, 1)
        row.addWidget(self.angle_label)
        return row

    def _build_hold(self) -> None:
        """The shown frame's hold (Aseprite's frame duration), its ms and the view it edits."""
        self.hold = QDoubleSpinBox()
        self.hold.setRange(*HOLD_RANGE)
        self.hold.setDecimals(2)
        self.hold.setSingleStep(0.5)
        self.hold.setValue(1.0)
        self.hold.setSuffix("×")
        self.hold.setKeyboardTracking(False)  # one edit per typed value, not per digit
        self.hold.setToolTip(
            "Hold the shown frame: how many frame steps it stays on screen (pause to edit)"
        )
        self.hold.setFocusPolicy(Qt.FocusPolicy.ClickFocus)
        self._hold_keys_through = ShortcutsThrough(self.hold)
        self.hold.lineEdit().returnPressed.connect(self.play_button.setFocus)
        self.hold_ms = QLabel("")
        self.hold_ms.setMinimumWidth(56)
        self.hold_ms.setToolTip("How long the shown frame lasts at this speed")
        self.hold_view = QComboBox()
        self.hold_view.setToolTip("The view whose frame the hold sets")

    def hold_row(self) -> QHBoxLayout:
        """Hold [×] and its duration in ms (with the view chooser when there are two views)."""
        row = QHBoxLayout()
        row.addWidget(QLabel("Hold"))
        row.addWidget(self.hold)
        row.addWidget(self.hold_ms)
        row.addWidget(self.hold_view)
        return row

    def set_enabled(self, on: bool) -> None:
        """Enable the transport and options (off when there is nothing to play)."""
        for widget in (self.play_button, self.scrub, self.speed, self.mode, self.inbetween):
            widget.setEnabled(on)


class ShortcutsThrough(QObject):
    """Lets the panel's shortcuts (Space, O) through a focused number box: keys that
    cannot be part of a number are not typed into it."""

    TYPED = frozenset("0123456789.,+-")

    def __init__(self, box: QDoubleSpinBox) -> None:
        super().__init__(box)
        box.installEventFilter(self)
        box.lineEdit().installEventFilter(self)

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt API
        """A ShortcutOverride left unaccepted hands the key to the shortcut."""
        if event.type() == QEvent.Type.ShortcutOverride:
            text = event.text()  # type: ignore[attr-defined]
            if text and text.isprintable() and not set(text) <= self.TYPED:
                event.ignore()
                return True
        return super().eventFilter(watched, event)

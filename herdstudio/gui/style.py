"""The application's look: Qt's Fusion style with a dark palette and a few touches.

A palette (rather than a big style sheet) keeps ``palette(...)`` colours in the panels'
own style sheets meaningful, and a photo reads best on a dark neutral surround.
"""

from __future__ import annotations

from PySide6.QtGui import QColor, QPalette
from PySide6.QtWidgets import QApplication

ACCENT = QColor(64, 150, 240)

_COLORS = {
    QPalette.ColorRole.Window: QColor(45, 47, 52),
    QPalette.ColorRole.WindowText: QColor(222, 224, 228),
    QPalette.ColorRole.Base: QColor(33, 35, 39),
    QPalette.ColorRole.AlternateBase: QColor(50, 53, 58),
    QPalette.ColorRole.ToolTipBase: QColor(30, 32, 36),
    QPalette.ColorRole.ToolTipText: QColor(230, 230, 230),
    QPalette.ColorRole.Text: QColor(222, 224, 228),
    QPalette.ColorRole.Button: QColor(56, 59, 65),
    QPalette.ColorRole.ButtonText: QColor(222, 224, 228),
    QPalette.ColorRole.BrightText: QColor(255, 90, 90),
    QPalette.ColorRole.Highlight: ACCENT,
    QPalette.ColorRole.HighlightedText: QColor(255, 255, 255),
    QPalette.ColorRole.Link: QColor(110, 180, 255),
    QPalette.ColorRole.Mid: QColor(120, 124, 132),
    QPalette.ColorRole.Dark: QColor(28, 30, 33),
    QPalette.ColorRole.PlaceholderText: QColor(130, 134, 140),
}

STYLE_SHEET = """
QToolBar { spacing: 3px; padding: 3px 6px; border: none; }
QToolBar QToolButton { padding: 4px 8px; border-radius: 4px; }
QToolBar QToolButton:checked { background: palette(highlight); color: white; }
QToolBar QToolButton:hover:!checked { background: rgba(255, 255, 255, 24); }
QTabBar::tab { padding: 6px 18px; }
QLabel#hint { color: palette(mid); }
QLabel#sectionTitle { font-weight: bold; padding: 6px 4px 2px 4px; }
QLabel#placeholder { color: palette(mid); font-size: 15px; }
QListWidget { border: none; }
QStatusBar QLabel { padding: 0 4px; }
"""


def apply_theme(app: QApplication) -> None:
    """Give the whole application herdstudio's dark theme."""
    app.setStyle("Fusion")
    palette = QPalette()
    for role, color in _COLORS.items():
        palette.setColor(role, color)
    disabled = QColor(120, 122, 128)
    for role in (
        QPalette.ColorRole.Text,
        QPalette.ColorRole.ButtonText,
        QPalette.ColorRole.WindowText,
    ):
        palette.setColor(QPalette.ColorGroup.Disabled, role, disabled)
    app.setPalette(palette)
    app.setStyleSheet(STYLE_SHEET)

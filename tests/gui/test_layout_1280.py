"""Issue 13 (7): at 1280 px wide the cut panel keeps Accept, Discard and Fit on screen."""

import pytest
from PySide6.QtCore import QPoint, QSettings
from PySide6.QtGui import QFont
from PySide6.QtWidgets import QToolButton

from herdstudio.gui.main_window import MainWindow
from herdstudio.gui.recovery import RecoveryStore


@pytest.fixture
def desktop_font(qapp):
    """A 12 pt UI font, as on a typical desktop (offscreen Qt defaults to 9 pt)."""
    old = qapp.font()
    font = QFont(old)
    font.setPointSizeF(12.0)
    qapp.setFont(font)
    yield
    qapp.setFont(old)


def test_cut_commands_stay_visible_at_1280_px(qtbot, tmp_path, desktop_font):
    settings = QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat)
    window = MainWindow(settings=settings, recovery=RecoveryStore(tmp_path / "r"))
    qtbot.addWidget(window)
    window.resize(1280, 800)
    window.show()
    qtbot.waitExposed(window)
    cut = window.panels["cut"]
    for name in ("accept", "discard", "fit", "rerun"):
        action = cut.actions_by_name[name]
        shown = [
            w for w in action.associatedObjects() if isinstance(w, QToolButton) and w.isVisible()
        ]
        assert shown, f"{name} has no visible button at 1280 px"
        button = shown[0]
        right = button.mapTo(window, QPoint(button.width(), 0)).x()
        assert 0 < right <= window.width(), (name, right)

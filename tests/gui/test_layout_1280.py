"""Issue 13 (7): at 1280 px wide the cut panel keeps Accept, Discard and Fit on screen."""

from factories.shell_helpers import shown
from PySide6.QtCore import QPoint, QSettings
from PySide6.QtWidgets import QToolButton

from herdstudio.gui.main_window import MainWindow
from herdstudio.gui.recovery import RecoveryStore


def test_cut_commands_stay_visible_at_1280_px(qtbot, tmp_path, desktop_font):
    settings = QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat)
    window = MainWindow(settings=settings, recovery=RecoveryStore(tmp_path / "r"))
    shown(qtbot, window, (1280, 800))
    cut = window.panels["cut"]
    for name in ("accept", "discard", "fit", "rerun"):
        action = cut.actions_by_name[name]
        buttons = [
            w for w in action.associatedObjects() if isinstance(w, QToolButton) and w.isVisible()
        ]
        assert buttons, f"{name} has no visible button at 1280 px"
        button = buttons[0]
        right = button.mapTo(window, QPoint(button.width(), 0)).x()
        assert 0 < right <= window.width(), (name, right)

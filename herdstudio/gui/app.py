"""The GUI entry point: a QApplication, the project to open, the main window."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from PySide6.QtWidgets import QApplication

from herdstudio.gui.main_window import MainWindow
from herdstudio.gui.settings import APPLICATION, ORGANIZATION
from herdstudio.gui.style import apply_theme


def application(argv: Sequence[str] = ()) -> QApplication:
    """The running QApplication (created, named and themed on first use)."""
    app = QApplication.instance()
    if app is None:
        app = QApplication([sys.argv[0] if sys.argv else "herdstudio", *argv])
        app.setOrganizationName(ORGANIZATION)
        app.setApplicationName(APPLICATION)
        app.setApplicationDisplayName("herdstudio")
        apply_theme(app)
    return app  # type: ignore[return-value]


def open_window(project: Path | None = None, panel: str = "cut") -> MainWindow:
    """A main window on ``project`` (a project folder, a photo or a folder of photos)."""
    window = MainWindow()
    if project is not None:
        if (project / "project.json").is_file():
            window.document.open_project(project)
        else:
            window.document.new_from_photos([project])
    else:
        window.document.offer_recovery(None)
    window.show_panel(panel)
    return window


def main(project: Path | None = None, panel: str = "cut") -> int:
    """Run the application until its window closes; returns the exit code."""
    app = application()
    window = open_window(project, panel)
    window.show()
    return app.exec()

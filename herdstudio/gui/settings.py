"""Where the GUI keeps its window layout, recent projects and recovery files.

``HERDSTUDIO_SETTINGS`` (a path to an .ini file) and ``HERDSTUDIO_RECOVERY_DIR`` override
the per-user locations, so tests and scripted runs never touch the user's own settings.
QSettings holds only window geometry, dock/tab state and the recent-projects list.
"""

from __future__ import annotations

import os
from pathlib import Path

from PySide6.QtCore import QSettings, QStandardPaths

ORGANIZATION = "herdstudio"
APPLICATION = "herdstudio"
SETTINGS_ENV = "HERDSTUDIO_SETTINGS"
RECOVERY_ENV = "HERDSTUDIO_RECOVERY_DIR"
MAX_RECENT = 8


def make_settings() -> QSettings:
    """The QSettings: the ini file named by ``HERDSTUDIO_SETTINGS``, else the user's."""
    path = os.environ.get(SETTINGS_ENV)
    if path:
        return QSettings(path, QSettings.Format.IniFormat)
    return QSettings(ORGANIZATION, APPLICATION)


def recovery_root() -> Path:
    """The folder holding recovery copies: ``HERDSTUDIO_RECOVERY_DIR``, else app data/recovery."""
    path = os.environ.get(RECOVERY_ENV)
    if path:
        return Path(path)
    base = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.AppDataLocation)
    return Path(base or Path.home() / ".herdstudio") / "recovery"


def recent_projects(settings: QSettings) -> list[str]:
    """Recently opened project folders, newest first (only those that still exist)."""
    value = settings.value("recent", [])
    items = [value] if isinstance(value, str) else list(value or [])
    return [item for item in items if item and Path(item).is_dir()]


def add_recent_project(settings: QSettings, folder: str | os.PathLike[str]) -> list[str]:
    """Put ``folder`` first in the recent-projects list; returns the new list."""
    folder = str(Path(folder).resolve())
    items = [folder] + [item for item in recent_projects(settings) if item != folder]
    items = items[:MAX_RECENT]
    settings.setValue("recent", items)
    return items

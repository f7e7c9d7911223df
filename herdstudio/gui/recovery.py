"""Autosave to a recovery copy, and finding the copies a crashed session left behind.

Each open project autosaves (when it has unsaved edits) into its own folder under the
recovery root: a full project written with ``save_project`` plus ``recovery.json`` naming
the original project folder, the owning process and the time. A clean close or a save
removes the copy; a copy whose owner is gone (the process died) is an *orphan*, and
opening that project again offers to restore it. The original folder is never touched by
autosave, so a crash mid-write can lose at most the last autosave interval.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
import time
import uuid
from dataclasses import dataclass, replace
from pathlib import Path

from herdstudio.core.project.check import is_template_path
from herdstudio.core.project.disk import io as project_io
from herdstudio.core.project.disk.atomic import atomic_write_json
from herdstudio.core.project.model import Project, View

log = logging.getLogger(__name__)
META = "recovery.json"
PROJECT_DIR = "project"
AUTOSAVE_LOCK_WAIT = 0.5
"""Autosave holds the recovery copy's lock like any saver; it does not wait long for it."""
LIVE_OWNERS: set[str] = set()
"""Owners (one per open window) alive in this process."""


@dataclass(frozen=True)
class RecoveryEntry:
    """One recovery copy on disk."""

    folder: Path
    original: Path | None
    saved_at: float
    pid: int
    owner: str

    @property
    def project_folder(self) -> Path:
        return self.folder / PROJECT_DIR

    def describe(self) -> str:
        when = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(self.saved_at))
        name = self.original.name if self.original else "an unsaved project"
        return f"{name}, autosaved {when}"


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _key(original: Path | None, owner: str) -> str:
    if original is None:
        return f"untitled-{owner}"
    return hashlib.sha1(str(Path(original).resolve()).encode()).hexdigest()[:16]


class RecoveryStore:
    """The recovery copies under ``root``; ``owner`` identifies this window's copies."""

    def __init__(self, root: Path, owner: str | None = None) -> None:
        self.root = Path(root)
        self.owner = owner or uuid.uuid4().hex[:12]
        LIVE_OWNERS.add(self.owner)

    def release(self) -> None:
        """This window is closing: its copies (if any remain) become orphans."""
        LIVE_OWNERS.discard(self.owner)

    def folder_for(self, original: Path | None) -> Path:
        return self.root / _key(original, self.owner)

    def write(self, project: Project, original: Path | None) -> Path:
        """Write a recovery copy of ``project`` (which stays untouched, folder included)."""
        folder = self.folder_for(original)
        copy = project.detached()
        copy.views = {k: _absolute_view(copy, v) for k, v in copy.views.items()}
        copy.folder = None
        project_io.save_project(copy, folder / PROJECT_DIR, wait=AUTOSAVE_LOCK_WAIT)
        meta = {
            "original": str(Path(original).resolve()) if original else None,
            "saved_at": time.time(),
            "pid": os.getpid(),
            "owner": self.owner,
        }
        atomic_write_json(folder / META, meta)
        return folder

    def clear(self, original: Path | None) -> None:
        """Remove this window's copy for ``original`` (after a save or a clean close)."""
        folder = self.folder_for(original)
        if folder.is_dir():
            shutil.rmtree(folder, ignore_errors=True)

    def entries(self) -> list[RecoveryEntry]:
        """Every readable recovery copy, newest first."""
        found = []
        for meta_path in self.root.glob(f"*/{META}"):
            try:
                meta = json.loads(meta_path.read_text())
                original = Path(meta["original"]) if meta.get("original") else None
                entry = RecoveryEntry(
                    meta_path.parent,
                    original,
                    float(meta["saved_at"]),
                    int(meta["pid"]),
                    str(meta["owner"]),
                )
            except (OSError, ValueError, KeyError, TypeError) as error:
                log.warning("ignoring unreadable recovery file %s: %s", meta_path, error)
                continue
            found.append(entry)
        return sorted(found, key=lambda e: e.saved_at, reverse=True)

    def orphans(
        self, original: Path | None = None, *, any_project: bool = False
    ) -> list[RecoveryEntry]:
        """Copies left by a session that is gone: for ``original`` (None = unsaved projects)."""
        wanted = str(Path(original).resolve()) if original else None
        result = []
        for entry in self.entries():
            if entry.owner in LIVE_OWNERS and entry.pid == os.getpid():
                continue
            if entry.pid != os.getpid() and _pid_alive(entry.pid):
                continue
            if any_project or (str(entry.original) if entry.original else None) == wanted:
                result.append(entry)
        return result

    def restore(self, entry: RecoveryEntry) -> Project:
        """Adopt an orphan copy and load it as the project of ``entry.original``.

        The copy becomes this window's recovery copy; saving goes to the original folder.
        Photos resolve against the original folder when they are there, else the copy.
        """
        folder = self.folder_for(entry.original)
        if folder != entry.folder:
            shutil.rmtree(folder, ignore_errors=True)
            shutil.move(str(entry.folder), str(folder))
        project = project_io.load_project(folder / PROJECT_DIR)
        project.views = {
            k: _restored_view(project, v, entry.original) for k, v in project.views.items()
        }
        project.folder = entry.original
        return project

    def discard(self, entry: RecoveryEntry) -> None:
        """Delete a copy the user chose not to restore."""
        shutil.rmtree(entry.folder, ignore_errors=True)


def _absolute_view(project: Project, view: View) -> View:
    """The view with its photo and template file paths made absolute against the project's
    folder (so a copy saved elsewhere finds them; never against the working directory)."""
    view = replace(view, image=str(project.image_path(view.id).resolve()))
    relative = is_template_path(view.template) and not Path(view.template).is_absolute()
    if relative and project.folder is not None:
        view = replace(view, template=str((project.folder / view.template).resolve()))
    return view


def _restored_view(copy: Project, view: View, original: Path | None) -> View:
    """A restored view: photo and template files relative to the original folder when they
    are there, else absolute inside the recovery copy."""
    files = [view.image] + ([view.template] if is_template_path(view.template) else [])
    inside = original is not None and all((original / f).is_file() for f in files)
    return view if inside else _absolute_view(copy, view)

"""The open project as a document: new, open, save, save as, autosave, recovery, close.

Every user-facing question or error goes through the ``Prompts`` of the window (one
method each), so tests can answer them and no flow here opens a dialog by itself. A
failed save keeps the document dirty; autosave writes only the recovery copy, never the
project folder, and never marks the document clean.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Protocol

from PySide6.QtCore import QObject, QSettings, Signal

from herdstudio.core.errors import HerdstudioError
from herdstudio.core.project.changes import carry_known
from herdstudio.core.project.disk import io as project_io
from herdstudio.core.project.model import TABLE_FIELDS, VALUE_FIELDS, Project, ViewAxis
from herdstudio.core.project.outputs import check_save_folder
from herdstudio.gui.recovery import RecoveryEntry, RecoveryStore
from herdstudio.gui.session import Session
from herdstudio.gui.settings import add_recent_project
from herdstudio.gui.workers import JobRunner

log = logging.getLogger(__name__)
PHOTO_SUFFIXES = (".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp", ".webp")
MAX_VIEWS = 2
SAVE_LOCK_WAIT = 2.0
"""Seconds a GUI save waits for another saver of the folder (a `herdstudio run`, say)."""
SAVE_JOB, AUTOSAVE_JOB, OPEN_JOB = "save", "autosave", "open project"


class Prompts(Protocol):
    """The questions a document flow may ask the user."""

    def show_error(self, title: str, message: str) -> None: ...
    def ask_restore(self, entry: RecoveryEntry) -> bool: ...
    def ask_views(self, photos: list[Path]) -> tuple[list[ViewAxis], list[str]] | None: ...
    def ask_save_folder(self) -> Path | None: ...
    def ask_save_changes(self) -> str:
        """ "save", "discard" or "cancel"."""
        ...


def photos_in(paths: list[Path]) -> list[Path]:
    """The photos named by ``paths`` (files, or the photos inside folders), sorted."""
    found: list[Path] = []
    for path in paths:
        if path.is_dir():
            found += sorted(p for p in path.iterdir() if p.suffix.lower() in PHOTO_SUFFIXES)
        else:
            found.append(path)
    return found


class Document(QObject):
    """Project file flows for one window. ``message(text)`` reports to the status bar."""

    message = Signal(str)
    folder_changed = Signal()

    def __init__(
        self,
        session: Session,
        settings: QSettings,
        recovery: RecoveryStore,
        prompts: Prompts,
        parent: QObject | None = None,
    ) -> None:
        super().__init__(parent)
        self.session = session
        self.settings = settings
        self.recovery = recovery
        self.prompts = prompts
        self._recovery_key: Path | None = None
        self._save_again = False

    @property
    def folder(self) -> Path | None:
        return self.session.project.folder

    @property
    def dirty(self) -> bool:
        return not self.session.undo_stack.isClean()

    def new_from_photos(self, paths: list[Path]) -> bool:
        """Start a project from one or two photos (or a folder of photos)."""
        photos = photos_in(paths)
        if not photos:
            self.prompts.show_error("New project", "No photo found (JPEG, PNG, TIFF, BMP or WebP).")
            return False
        if len(photos) > MAX_VIEWS:
            self.message.emit(
                f"{len(photos)} photos found: the project uses the first {MAX_VIEWS}."
            )
            photos = photos[:MAX_VIEWS]
        answer = self.prompts.ask_views(photos)
        if answer is None:
            return False
        axes, templates = answer
        try:
            project = project_io.new_project(
                [str(p) for p in photos], axes=axes, templates=templates
            )
        except HerdstudioError as error:
            self.prompts.show_error("Cannot start a project", str(error))
            return False
        self._replace(project)
        return True

    def open_project(self, folder: Path) -> bool:
        """Open a project folder; offers to restore edits a crashed session left."""
        try:
            project = project_io.load_project(folder)
        except HerdstudioError as error:
            self.prompts.show_error("Cannot open the project", str(error))
            return False
        self._opened(project, Path(folder))
        return True

    def open_in_background(self, folder: Path, runner: JobRunner) -> None:
        """File > Open: read the project (its masks) in a worker and show it once read;
        the window answers meanwhile. Edits made to the old project while it is read are
        asked about again (``maybe_close``) before it is replaced."""
        stack = self.session.undo_stack
        old, state = self.session.project, (stack.index(), stack.count())

        def done(project: Project) -> None:
            same = self.session.project is old and (stack.index(), stack.count()) == state
            if same or self.maybe_close():
                self._opened(project, Path(folder))

        failed = lambda error: self.prompts.show_error("Cannot open the project", error)  # noqa: E731
        runner.run(OPEN_JOB, lambda _p: project_io.load_project(folder), done, failed)
        self.message.emit(f"Opening {folder}…")

    def _opened(self, project: Project, folder: Path) -> None:
        project.folder = folder
        self._replace(project)
        add_recent_project(self.settings, folder)
        self.offer_recovery(folder)

    def offer_recovery(self, folder: Path | None) -> bool:
        """If a crashed session left edits of ``folder`` (None = unsaved), offer them."""
        for entry in self.recovery.orphans(folder):
            if not self.prompts.ask_restore(entry):
                self.recovery.discard(entry)
                continue
            try:
                project = self.recovery.restore(entry)
            except HerdstudioError as error:
                self.prompts.show_error("Cannot restore the unsaved edits", str(error))
                return False
            self._replace(project, clear_recovery=False)
            self.session.undo_stack.resetClean()
            self.message.emit("Unsaved edits restored: save to keep them.")
            return True
        return False

    def save(self) -> bool:
        """Save to the project's folder (asks for one if it has none)."""
        if self.folder is None:
            return self.save_as()
        return self._save_to(self.folder)

    def save_as(self, folder: Path | None = None) -> bool:
        """Save to a new folder chosen by the user (or ``folder``)."""
        folder = folder or self.prompts.ask_save_folder()
        if folder is None:
            return False
        try:
            check_save_folder(folder, self.session.project)
        except HerdstudioError as error:
            self.prompts.show_error("Cannot save the project", str(error))
            return False
        return self._save_to(Path(folder))

    def _save_to(self, folder: Path) -> bool:
        old_key = self._recovery_key
        try:
            project_io.save_project(self.session.project, folder, wait=SAVE_LOCK_WAIT)
        except (HerdstudioError, OSError) as error:
            self.prompts.show_error("Cannot save the project", str(error))
            return False
        self.session.project.folder = folder
        self.session.undo_stack.setClean()
        self.recovery.clear(old_key)
        self._recovery_key = folder
        add_recent_project(self.settings, folder)
        self.folder_changed.emit()
        self.message.emit(f"Saved {folder}")
        return True

    def save_in_background(self, runner: JobRunner) -> None:
        """Ctrl+S: write a snapshot of the project in a worker, so the window never waits
        for the disk. Edits made meanwhile stay unsaved (the document stays dirty); a
        failure is shown and keeps it dirty. A project not on disk yet asks for its
        folder and is saved at once (``save``)."""
        if self.folder is None:
            self.save()
            return
        if runner.is_running(SAVE_JOB):
            self._save_again = True  # once this one has written (never two at a time)
            return
        project, folder = self.session.project, self.folder
        before, copy = project.detached(), project.detached()
        carry_known(project, copy)  # the copy is checked against other programs' saves

        def work(_progress: object) -> Path:
            return project_io.save_project(copy, folder, wait=SAVE_LOCK_WAIT)

        saved = lambda _: self._saved(project, before, copy, runner)  # noqa: E731
        runner.run(SAVE_JOB, work, saved, self._save_failed)
        self.message.emit(f"Saving {folder}…")

    def _saved(self, project: Project, before: Project, copy: Project, runner: JobRunner) -> None:
        """The background save wrote ``copy``: clean if nothing changed since ``before``."""
        if self.session.project is not project:
            return  # another project was opened meanwhile (that one asked to be saved)
        carry_known(copy, project)
        unchanged = _same_state(before, project)
        for view_id, view in copy.views.items():  # photos copied into the folder
            if project.views.get(view_id) is before.views.get(view_id) is not view:
                project.views[view_id] = view
        project.folder = copy.folder
        if unchanged:
            self.session.undo_stack.setClean()
        self.recovery.clear(self._recovery_key)
        self._recovery_key = project.folder
        add_recent_project(self.settings, project.folder)
        self.folder_changed.emit()
        self.message.emit(f"Saved {project.folder}")
        if self._save_again:
            self._save_again = False
            self.save_in_background(runner)

    def _save_failed(self, message: str) -> None:
        self._save_again = False
        self.prompts.show_error("Cannot save the project", message)

    def autosave(self) -> bool:
        """Write the recovery copy if there are unsaved edits; True if written."""
        if not self.dirty or not self.session.project.views:
            return False
        try:
            self.recovery.write(self.session.project, self._recovery_key)
        except (HerdstudioError, OSError) as error:
            log.warning("autosave failed: %s", error)
            self.message.emit(f"Autosave failed: {error}")
            return False
        return True

    def autosave_in_background(self, runner: JobRunner) -> None:
        """The autosave timer: ``autosave`` in a worker, on a snapshot of the project."""
        if not self.dirty or not self.session.project.views or runner.is_running(AUTOSAVE_JOB):
            return
        project, key = self.session.project.detached(), self._recovery_key

        def done(_: object) -> None:
            if not self.dirty:  # saved meanwhile: the copy is not needed
                self.recovery.clear(self._recovery_key)

        failed = lambda error: self.message.emit(f"Autosave failed: {error}")  # noqa: E731
        runner.run(AUTOSAVE_JOB, lambda _p: self.recovery.write(project, key), done, failed)

    def maybe_close(self) -> bool:
        """Ask to save unsaved edits; False if the user cancels closing."""
        if not self.dirty:
            return True
        answer = self.prompts.ask_save_changes()
        if answer == "save":
            return self.save()
        return answer == "discard"

    def closed(self) -> None:
        """The window closed cleanly: its recovery copy is not needed any more."""
        self.recovery.clear(self._recovery_key)
        self.recovery.release()

    def _replace(self, project: Project, *, clear_recovery: bool = True) -> None:
        if clear_recovery:
            self.recovery.clear(self._recovery_key)
        self.session.set_project(project)
        self._recovery_key = self.folder
        self.folder_changed.emit()


def _same_state(a: Project, b: Project) -> bool:
    """Whether ``b`` holds the very values ``a`` held (values are frozen: identity is enough)."""
    for name in TABLE_FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        if x.keys() != y.keys() or any(x[k] is not y[k] for k in x):
            return False
    return all(getattr(a, name) is getattr(b, name) for name in VALUE_FIELDS)

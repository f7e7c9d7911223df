"""What one save writes: every file's name in the folder, the files to write, and the
cleanup after it (masks and matrices project.json no longer names, killed saves' temps).

Names are content-addressed (``masks/ID-DIGEST.png``, ``results/distances-VIEW-DIGEST.npy``),
so a file already in place is never rewritten and a crash leaves the old files intact.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from herdstudio.core.errors import HerdstudioError, ProjectFileError
from herdstudio.core.project.check import is_template_path
from herdstudio.core.project.disk.atomic import (
    TEMP_PREFIX,
    atomic_copy_file,
    atomic_save_npy,
    fsync_folder,
)
from herdstudio.core.project.disk.folder_files import PROJECT_FILE, check_matrix
from herdstudio.core.project.disk.imageio import image_info, save_mask
from herdstudio.core.project.model import Distances, Project, Snapshot, View, mask_digest

IMAGES, MASKS, RESULTS, TEMPLATES = "images", "masks", "results", "templates"
STALE_TEMP_SECONDS = 3600
"""Temp files older than this are leftovers of a crashed save and are removed."""


class SavePlan:
    """Names every file of the project being saved and records what must be written.

    ``encode_project`` calls its ``name_*`` methods; ``write_files`` then writes what is not
    in place yet. It also serves as the ``ProjectFiles`` of the in-memory arrays, so that the
    document can be validated before anything touches the disk.

    Parameters
    ----------
    project : Project
        The project being saved (read only).
    target : Path
        The folder it is saved to (its own folder, or a new one for Save as).
    """

    def __init__(self, project: Project, target: Path):
        self.target = target
        self.source = project.folder
        self.copies: dict[str, Path] = {}
        self.masks: dict[str, np.ndarray] = {}
        self.matrices: dict[str, np.ndarray] = {}
        self.referenced: set[str] = set()
        self.moved_views: dict[str, View] = {}
        self.created: list[Path] = []

    # -- naming (called by encode_project)
    def name_image(self, view: View) -> str:
        relative = self._place(view.image, IMAGES, f"photo of view {view.id!r}")
        if relative != view.image:
            self.moved_views[view.id] = replace(self.moved_views.get(view.id, view), image=relative)
        return relative

    def name_template(self, view: View) -> str:
        if not is_template_path(view.template):
            return view.template
        relative = self._place(view.template, TEMPLATES, f"template of view {view.id!r}")
        if relative != view.template:
            self.moved_views[view.id] = replace(
                self.moved_views.get(view.id, view), template=relative
            )
        return relative

    def name_mask(self, snapshot: Snapshot) -> str:
        relative = f"{MASKS}/{snapshot.id}-{mask_digest(snapshot.mask)}.png"
        self.masks[relative] = snapshot.mask
        self.referenced.add(relative)
        return relative

    def name_matrix(self, view_id: str, distances: Distances) -> str:
        matrix = np.ascontiguousarray(distances.matrix)
        digest = hashlib.sha1(matrix.tobytes() + repr(matrix.shape).encode()).hexdigest()[:16]
        relative = f"{RESULTS}/distances-{view_id}-{digest}.npy"
        self.matrices[relative] = matrix
        self.referenced.add(relative)
        return relative

    def _place(self, path: str, subfolder: str, what: str) -> str:
        """The project-relative name of a file, planning a copy when it lies outside."""
        source = Path(path)
        if not source.is_absolute():
            source = (self.source or Path.cwd()) / source
        if not source.is_file():
            raise ProjectFileError(f"the {what} is missing: {source}")
        target_root, real = self.target.resolve(), source.resolve()
        if real.is_relative_to(target_root):
            relative = real.relative_to(target_root).as_posix()
        else:
            relative = self._copy_name(source, subfolder)
            self.copies[relative] = source
        self.referenced.add(relative)
        return relative

    def _copy_name(self, source: Path, subfolder: str) -> str:
        """``subfolder/NAME`` for a copy of ``source``, suffixed by a hash on a name clash."""
        name = re.sub(r"[^\w.-]", "_", source.name).lstrip(".") or "file"
        relative = f"{subfolder}/{name}"
        existing = self.target / relative
        planned = self.copies.get(relative)
        if planned is not None and _same_file(planned, source):
            return relative
        if planned is None and (not existing.exists() or existing.is_symlink()):
            return relative
        if planned is None and _same_file(existing, source):
            return relative
        stem, suffix = os.path.splitext(name)
        return f"{subfolder}/{stem}-{_file_digest(source)[:8]}{suffix}"

    # -- ProjectFiles over the in-memory project (validation before writing)
    def image_size(self, path: str, field: str) -> tuple[int, int]:
        source = self.copies.get(path) or self.target / path
        try:
            info = image_info(source)
        except HerdstudioError as error:
            raise ProjectFileError(str(error), field=field) from None
        return info.width, info.height

    def mask(self, path: str, field: str, shape: tuple[int, int]) -> np.ndarray:
        return self.masks[path]

    def matrix(self, path: str, field: str, size: int) -> np.ndarray:
        return check_matrix(self.matrices[path], path, size, file=PROJECT_FILE, field=field)

    def template(self, path: str, field: str) -> None:
        """Template files were checked to exist when they were named."""

    # -- writing
    def _created(self, path: Path) -> None:
        """Record ``path`` as new (to remove if the save fails) unless it exists already."""
        if not (path.exists() or path.is_symlink()):
            self.created.append(path)

    def remove_created(self) -> None:
        """Remove the files this save wrote that did not exist before (after a failure)."""
        for path in reversed(self.created):
            with contextlib.suppress(OSError):
                path.unlink()

    def write_files(self) -> None:
        """Write every planned file that is not already in place (before project.json)."""
        for sub in {Path(r).parent for r in self.referenced}:
            (self.target / sub).mkdir(parents=True, exist_ok=True)
        self.target.mkdir(parents=True, exist_ok=True)
        for relative, source in self.copies.items():
            existing = self.target / relative
            if existing.is_symlink() or not existing.is_file() or not _same_file(existing, source):
                self._created(existing)
                atomic_copy_file(source, existing, sync_folder=False)
        for relative, mask in self.masks.items():
            if not (self.target / relative).is_file():
                self._created(self.target / relative)
                save_mask(self.target / relative, mask, sync_folder=False)
        for relative, matrix in self.matrices.items():
            if not (self.target / relative).is_file():
                self._created(self.target / relative)
                atomic_save_npy(self.target / relative, matrix, sync_folder=False)
        for sub in {Path(r).parent for r in self.referenced}:
            fsync_folder(self.target / sub)  # the new names are durable before project.json


def _file_digest(path: Path) -> str:
    digest = hashlib.sha1()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _same_file(a: Path, b: Path) -> bool:
    """Whether two files hold the same bytes."""
    try:
        if a.stat().st_size != b.stat().st_size:
            return False
        return _file_digest(a) == _file_digest(b)
    except OSError:
        return False


def remove_unreferenced(target: Path, referenced: set[str]) -> None:
    """After a save: drop masks and matrices project.json no longer names, and killed saves' temps.

    Photos and templates are left alone (the user may have put them there). A file that
    cannot be removed is left: it is harmless and the next save tries again.

    Parameters
    ----------
    target : pathlib.Path
        The project folder, its lock held.
    referenced : set of str
        The folder-relative names the new project.json refers to.
    """
    now = time.time()
    for sub in ("", IMAGES, MASKS, RESULTS, TEMPLATES):
        folder = target / sub
        if not folder.is_dir():
            continue
        for path in folder.iterdir():
            try:
                if path.is_symlink() or not path.is_file():
                    continue
                unused = (
                    sub in (MASKS, RESULTS)
                    and path.suffix in (".png", ".npy")
                    and f"{sub}/{path.name}" not in referenced
                )
                # The lock is held: a temp file of a save is a killed save's; a template's
                # may be the template editor's, so only an old one is removed there.
                old = sub != TEMPLATES or now - path.stat().st_mtime > STALE_TEMP_SECONDS
                stale = path.name.startswith(TEMP_PREFIX) and old
                if unused or stale:
                    path.unlink()
            except OSError:
                pass

"""The project folder on disk: ``NAME.herd/`` <-> ``Project``.

Layout::

    gallop.herd/
      project.json            everything but arrays (see project_schema)
      images/                 the source photos, copied in on the first save
      masks/ID-DIGEST.png     one 8-bit 0/255 PNG per snapshot, cropped to its bbox
      results/*.npy           distance matrices (allow_pickle=False)
      templates/*.json        custom skeleton templates a view refers to (if any)

``load_project`` validates everything and never writes. ``save_project`` writes new
files under new (content-addressed) names first, ``project.json`` last with
``os.replace``, then removes what the new project.json no longer refers to; a crash at
any moment leaves a folder that loads as the old or the new project. Every saver holds
the folder's lock (``lock.folder_lock``) while it writes, so saves never interleave; a
load that races a save (its project.json replaced, old masks removed, while it reads)
notices that project.json changed and starts over, so it never sees a half state.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from herdstudio.core.errors import (
    HerdstudioError,
    InputFileError,
    ProjectError,
    ProjectFileError,
    ProjectFormatError,
)
from herdstudio.core.project.changes import check_unchanged, remember, was_loaded
from herdstudio.core.project.check import is_template_path, parse_axis
from herdstudio.core.project.disk.atomic import (
    TEMP_PREFIX,
    atomic_copy_file,
    atomic_save_npy,
    atomic_write_bytes,
    dumps_json,
    fsync_folder,
)
from herdstudio.core.project.disk.folder_files import (
    PROJECT_FILE,
    FolderFiles,
    check_matrix,
    message_without_path,
    parse_json,
)
from herdstudio.core.project.disk.imageio import image_info, save_mask
from herdstudio.core.project.disk.lock import DEFAULT_WAIT, folder_lock
from herdstudio.core.project.disk.safefile import (
    read_limited,
)
from herdstudio.core.project.migrate import migrate
from herdstudio.core.project.model import (
    Distances,
    Project,
    Snapshot,
    View,
    ViewAxis,
    mask_digest,
)
from herdstudio.core.project.schema import decode_project, encode_project

IMAGES, MASKS, RESULTS, TEMPLATES = "images", "masks", "results", "templates"
MAX_PROJECT_BYTES = 256 << 20
"""Largest project.json read (256 MB: about a million snapshots)."""
LOAD_ATTEMPTS = 5
"""Loads restarted when a concurrent save replaced project.json mid-read."""
STALE_TEMP_SECONDS = 3600
"""Temp files older than this are leftovers of a crashed save and are removed."""

DEFAULT_AXES = ("side", "top", "front")
"""Axes ``new_project`` gives the first, second and third photo (then ``side``)."""


# ---------------------------------------------------------------------------- loading


def load_project(folder: str | os.PathLike[str]) -> Project:
    """Read and validate a project folder; raises a ``ProjectError`` naming file and field.

    A save racing the load (another process replaced project.json and removed files
    the old one named) is detected and the load starts over on the new project.json.

    Parameters
    ----------
    folder : str or os.PathLike
        A ``NAME.herd`` folder holding ``project.json``, its masks, matrices and photos.

    Returns
    -------
    Project
        Every field checked against the schema and every referenced file read; masks are
        bool (h, w) arrays covering their snapshot's bbox (x, y, w, h) in photo pixels.

    Raises
    ------
    ProjectError
        ``ProjectFileError`` (missing or unreadable file), ``ProjectFormatError`` (bad
        JSON or field), ``ProjectVersionError`` (a schema this version cannot read) or
        ``ProjectReferenceError`` (an id or file that does not exist); the message names
        the file and the field.
    """
    folder = Path(folder).absolute()
    file = folder / PROJECT_FILE
    if not folder.is_dir():
        raise ProjectFileError("no such project folder", file=str(folder))
    for attempt in range(LOAD_ATTEMPTS):
        raw, stamp = _read_project_file(folder, file)
        try:
            document = migrate(parse_json(raw, str(file)), str(file))
            project = decode_project(document, FolderFiles(folder), str(file))
        except ProjectFileError:
            if attempt + 1 < LOAD_ATTEMPTS and _stamp(file) != stamp:
                continue  # project.json was replaced while we read: read the new one
            raise
        project.folder = folder
        remember(project, file, raw)
        return project
    raise AssertionError("unreachable")  # pragma: no cover


def _stamp(file: Path) -> tuple[int, int, int] | None:
    """What changes when project.json is replaced (inode, size, mtime)."""
    try:
        info = file.stat()
    except OSError:
        return None
    return info.st_ino, info.st_size, info.st_mtime_ns


def _read_project_file(folder: Path, file: Path) -> tuple[bytes, tuple[int, int, int] | None]:
    """project.json's bytes (a regular file inside the folder, size bounded) and its stamp."""
    if not file.exists() and not file.is_symlink():
        raise ProjectFileError("not a herdstudio project (project.json is missing)", file=str(file))
    try:
        inside = file.resolve().parent == folder.resolve()
    except (OSError, RuntimeError):
        inside = False
    if not inside:
        message = "is a link to a file outside the project folder; herdstudio refuses it"
        raise ProjectFileError(message, file=str(file))
    stamp = _stamp(file)
    try:
        raw = read_limited(file, limit=MAX_PROJECT_BYTES, what="project file")
    except InputFileError as error:
        raise ProjectFileError(message_without_path(error, file), file=str(file)) from None
    return raw, stamp


# ---------------------------------------------------------------------------- saving


def save_project(
    project: Project,
    folder: str | os.PathLike[str] | None = None,
    *,
    wait: float = DEFAULT_WAIT,
    overwrite_changes: bool = False,
) -> Path:
    """Write ``project`` into ``folder`` (default: ``project.folder``) atomically.

    Photos and templates given by absolute path are copied in and the views point at
    the copies; ``project.folder`` is set to the folder. Nothing is written when the
    project would not load back (the ``ProjectError`` says why). The folder's lock is
    held while writing; another saver holding it for over ``wait`` seconds gives a
    ``ProjectLockedError`` naming it. A project loaded from this folder is not saved over
    a project.json another program wrote since (``ProjectChangedError``) unless
    ``overwrite_changes``.


    Parameters
    ----------
    project : Project
        Saved as it is; ``project.folder`` and views given by absolute path are updated.
    folder : str or os.PathLike, optional
        Where to write (created if missing); default ``project.folder``.

    Returns
    -------
    pathlib.Path
        The absolute project folder.

    Raises
    ------
    ProjectError
        When there is no folder to save to, or the project would not load back; nothing
        is written then.
    """
    if folder is None and project.folder is None:
        raise ProjectFileError("the project was never saved: choose a folder to save it in")
    target = Path(folder if folder is not None else project.folder).absolute()
    if target.exists() and not target.is_dir():
        raise ProjectFileError("exists and is not a folder", file=str(target))
    plan = _SavePlan(project, target)
    document = encode_project(
        project,
        image=plan.name_image,
        template=plan.name_template,
        mask=plan.name_mask,
        matrix=plan.name_matrix,
    )
    try:
        decode_project(document, plan, str(target / PROJECT_FILE))
    except ProjectError as error:
        raise type(error)(f"nothing was saved: {error}") from None
    try:
        target.mkdir(parents=True, exist_ok=True)
        with folder_lock(target, wait=wait):
            if not overwrite_changes:
                check_unchanged(project, target / PROJECT_FILE)
            text = dumps_json(document).encode("utf-8")
            try:
                plan.write_files()
                atomic_write_bytes(target / PROJECT_FILE, text)
            except OSError:
                plan.remove_created()  # a full disk leaves the folder as it was
                raise
            _remove_unreferenced(target, plan.referenced)
    except OSError as error:
        raise ProjectFileError(f"cannot save: {_os_reason(error)}", file=str(target)) from None
    project.views.update(plan.moved_views)
    project.folder = target
    if was_loaded(project):
        remember(project, target / PROJECT_FILE, text)
    return target


class _SavePlan:
    """Names every file of the project being saved and records what must be written.

    It also serves as the ``ProjectFiles`` of the in-memory arrays, so that the document
    can be validated before anything touches the disk.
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


def _os_reason(error: OSError) -> str:
    """``strerror: path`` of an OSError, without Python's ``[Errno N]`` decoration."""
    name = error.filename if error.filename is not None else ""
    return f"{error.strerror or error}" + (f" ({name})" if name else "")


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


def _remove_unreferenced(target: Path, referenced: set[str]) -> None:
    """After a save: drop masks and matrices project.json no longer names, and killed saves' temps.

    Photos and templates are left alone (the user may have put them there). A file that
    cannot be removed is left: it is harmless and the next save tries again.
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


# ---------------------------------------------------------------------------- new projects


def new_project(
    photos: Sequence[str | os.PathLike[str]],
    *,
    axes: Sequence[ViewAxis | str] | None = None,
    templates: str | Sequence[str] | None = None,
) -> Project:
    """A project with one view per photo, not yet saved (views hold absolute paths).

    ``axes`` gives each photo's view axis (default: side, top, front, then side);
    ``templates`` one template name or JSON path for all photos, or one per photo
    (default ``quadruped``). Raises ``ImageError`` for a photo that cannot be read.

    Parameters
    ----------
    photos : sequence of str or os.PathLike
        One photo per view, in view order.
    axes : sequence of str or (x, y, z), optional
        Each view's direction from the animal to the camera: ``"side"``, ``"top"``,
        ``"front"`` or a 3-vector (x right, y up, z towards the side camera).
    templates : str or sequence of str, optional
        A built-in template name or a JSON file, for all views or one per view.

    Returns
    -------
    Project
        One view per photo, named after its axis (``side``, ``top``...) or ``view01``...
        when that is taken or custom; absolute photo paths, no snapshots yet.

    Raises
    ------
    ImageError
        A photo that cannot be read.
    ProjectError
        Counts of ``axes`` or ``templates`` that do not match ``photos``, or a bad axis.
    """
    photos = [Path(p) for p in photos]
    if not photos:
        raise ProjectError("a project needs at least one photo")
    axis_list = _per_photo(axes, photos, "axes", default=None)
    template_list = _per_photo(templates, photos, "templates", default="quadruped")
    project = Project()
    for i, (photo, axis, template) in enumerate(zip(photos, axis_list, template_list, strict=True)):
        image_info(photo)  # a clear ImageError now rather than at the first cut
        if axis is None:
            axis = DEFAULT_AXES[i] if i < len(DEFAULT_AXES) else "side"
        try:
            axis = parse_axis(axis)
        except ValueError as error:
            raise ProjectFormatError(f"axis for {photo}: {error}") from None
        if is_template_path(template):
            template = str(Path(template).absolute())
        view_id = (
            axis if isinstance(axis, str) and axis not in project.views else project.new_id("view")
        )
        project.views[view_id] = View(
            id=view_id, image=str(photo.absolute()), axis=axis, template=template
        )
    return project


def _per_photo(values: Any, photos: list[Path], what: str, *, default: Any) -> list[Any]:
    """One value per photo from None (the default), a single string, or a sequence."""
    if values is None:
        return [default] * len(photos)
    if isinstance(values, str) and what == "templates":
        return [values] * len(photos)
    values = list(values) if not isinstance(values, str) else [values]
    if len(values) != len(photos):
        message = f"{len(values)} {what} given for {len(photos)} photo(s): give one per photo"
        raise ProjectFormatError(message)
    return values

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

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from herdstudio.core.errors import (
    InputFileError,
    ProjectError,
    ProjectFileError,
    ProjectFormatError,
)
from herdstudio.core.project.changes import check_unchanged, remember, was_loaded
from herdstudio.core.project.check import is_template_path, parse_axis
from herdstudio.core.project.disk.atomic import (
    atomic_write_bytes,
    dumps_json,
)
from herdstudio.core.project.disk.folder_files import (
    PROJECT_FILE,
    FolderFiles,
    message_without_path,
    parse_json,
)
from herdstudio.core.project.disk.imageio import image_info
from herdstudio.core.project.disk.lock import DEFAULT_WAIT, folder_lock
from herdstudio.core.project.disk.safefile import (
    read_limited,
)
from herdstudio.core.project.disk.save_plan import SavePlan, remove_unreferenced
from herdstudio.core.project.migrate import migrate_document
from herdstudio.core.project.model import (
    Project,
    View,
    ViewAxis,
)
from herdstudio.core.project.schema import decode_project, encode_project

MAX_PROJECT_BYTES = 256 << 20
"""Largest project.json read (256 MB: about a million snapshots)."""
LOAD_ATTEMPTS = 5
"""Loads restarted when a concurrent save replaced project.json mid-read."""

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
            document = migrate_document(parse_json(raw, str(file)), str(file))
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
    plan = SavePlan(project, target)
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
            remove_unreferenced(target, plan.referenced)
    except OSError as error:
        raise ProjectFileError(f"cannot save: {_os_reason(error)}", file=str(target)) from None
    project.views.update(plan.moved_views)
    project.folder = target
    if was_loaded(project):
        remember(project, target / PROJECT_FILE, text)
    return target


# ---------------------------------------------------------------------------- new projects


def new_project(
    photos: Sequence[str | os.PathLike[str]],
    *,
    axes: Sequence[ViewAxis | str] | None = None,
    templates: str | Sequence[str] | None = None,
) -> Project:
    """A project with one view per photo, not yet saved (views hold absolute paths).

    Parameters
    ----------
    photos : sequence of str or os.PathLike
        One photo per view, in view order.
    axes : sequence of str or (x, y, z), optional
        Each view's direction from the animal to the camera: ``"side"``, ``"top"``,
        ``"front"`` or a 3-vector (x right, y up, z towards the side camera); default
        ``DEFAULT_AXES``, then side.
    templates : str or sequence of str, optional
        A built-in template name or a JSON file, for all views or one per view (default
        ``quadruped``).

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


def _os_reason(error: OSError) -> str:
    """``strerror: path`` of an OSError, without Python's ``[Errno N]`` decoration."""
    name = error.filename if error.filename is not None else ""
    return f"{error.strerror or error}" + (f" ({name})" if name else "")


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

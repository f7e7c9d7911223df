"""The one output rule: no command or dialog writes over the project, its photos or its inputs.

``check_output`` is called by every writer (``export``, ``export-masks``, ``cut --out`` /
``--overlay``, ``fit --overlay``, ``distances --out``, the GUI's exports and Save as)
before any work, so a long computation never ends in a refused or half-done write.
``Protected`` holds the files and folders it guards; ``export.install`` asks it again for
each file it is about to replace (a name in OUT may be the photo, even with
``--overwrite``).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from herdstudio.core.errors import ExportError
from herdstudio.core.project.model import Project

PathLike = str | os.PathLike[str]


def _resolved(path: Path) -> Path:
    try:
        return path.resolve()
    except (OSError, RuntimeError):
        return path.absolute()


def _identity(path: Path) -> tuple[int, int] | None:
    """(device, inode) of an existing file (a hard link is the same file), else None."""
    try:
        info = os.stat(path)
    except (OSError, ValueError):
        return None
    return info.st_dev, info.st_ino


@dataclass
class Protected:
    """Files no output may replace (each with what it is) and a folder none may enter.

    Attributes
    ----------
    files : dict of Path to str
        Resolved paths and what each is ("the photo of view side").
    identities : dict of (device, inode) to str
        The same files by inode, so a hard link to one is caught.
    folder : Path or None
        The resolved project folder, or None.
    """

    files: dict[Path, str] = field(default_factory=dict)
    identities: dict[tuple[int, int], str] = field(default_factory=dict)
    folder: Path | None = None

    def add(self, path: PathLike, what: str) -> None:
        """Guard ``path`` (resolved; its inode too, so a hard link is caught)."""
        path = Path(path)
        self.files.setdefault(_resolved(path), what)
        identity = _identity(path)
        if identity is not None:
            self.identities.setdefault(identity, what)

    def problem(self, target: PathLike) -> str | None:
        """Why writing ``target`` would destroy a guarded file, or None."""
        target = Path(target)
        resolved = _resolved(target)
        if self.folder is not None and resolved.is_relative_to(self.folder):
            return f"it is inside the project folder {self.folder}"
        what = self.files.get(resolved)
        if what is None:
            identity = _identity(target)
            what = None if identity is None else self.identities.get(identity)
        return None if what is None else f"it is {what}"


def protected(project: Project | None = None, inputs: Iterable[PathLike] = ()) -> Protected:
    """What a command's outputs must never replace.

    Parameters
    ----------
    project : Project, optional
        Its folder and its views' photos are guarded.
    inputs : iterable of path-like
        The command's own input files.

    Returns
    -------
    Protected
    """
    guard = Protected()
    if project is not None:
        if project.folder is not None:
            guard.folder = _resolved(Path(project.folder))
        for view_id in project.views:
            guard.add(project.image_path(view_id), f"the photo of view {view_id}")
    for path in inputs:
        guard.add(path, "an input of this command")
    return guard


def check_output(
    path: PathLike,
    *,
    project: Project | None = None,
    inputs: Iterable[PathLike] = (),
    option: str = "",
    folder: bool = False,
    error: type[Exception] = ExportError,
) -> Protected:
    """Refuse an output ``path`` (a file, or with ``folder`` a folder) that cannot be written.

    Refused: the project's folder or anything inside it, its photos, the command's own
    ``inputs``, a folder where a file is meant (or a file where a folder is), a missing or
    read-only parent folder.

    Parameters
    ----------
    path : path-like
        The output.
    project : Project, optional
        The project whose files are guarded.
    inputs : iterable of path-like
        The command's own inputs.
    option : str
        The option that named ``path`` (``"--overlay"``), for the message.
    folder : bool
        ``path`` is a folder to write into, not a file.
    error : type of Exception
        The error raised.

    Returns
    -------
    Protected
        The guarded set, for per-file checks inside an output folder.

    Raises
    ------
    Exception
        Of type ``error``, saying why and what to do.
    """
    path = Path(path)
    name = f"cannot write {option} {path}".replace("  ", " ")
    guard = protected(project, inputs)
    problem = guard.problem(path)
    if problem is not None:
        where = "into" if folder else "to"
        raise error(f"{name}: refusing to write {where} it: {problem}; choose another path")
    if folder:
        if path.exists() and not path.is_dir():
            raise error(f"{name}: is a file, not a folder")
        return guard
    if path.is_dir():
        raise error(f"{name}: is a folder; give a file name")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise error(f"{name}: the folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise error(f"{name}: the folder {parent} is not writable")
    return guard


def check_save_folder(folder: PathLike, project: Project) -> None:
    """Refuse a Save as folder that holds anything or lies inside the project's own folder.

    The project's own folder, a new or an empty one are fine.

    Parameters
    ----------
    folder : path-like
        The chosen folder.
    project : Project
        The project being saved.

    Raises
    ------
    ExportError
        For a folder that holds files (a photo, another project) or lies inside the
        project's folder.
    """
    folder = Path(folder)
    resolved = _resolved(folder)
    own = None if project.folder is None else _resolved(Path(project.folder))
    if resolved == own:
        return
    if own is not None and resolved.is_relative_to(own):
        message = f"{folder}: it is inside the project folder {project.folder}"
        raise ExportError(f"cannot save into {message}; choose a new or empty folder")
    if folder.is_dir() and any(folder.iterdir()):
        raise ExportError(
            f"cannot save into {folder}: the folder is not empty (its files could be "
            "replaced or removed); choose a new or empty folder"
        )


def check_template_output(path: PathLike, project: Project) -> None:
    """Refuse a template file over the project's own files.

    Refused: ``project.json``, a photo, or a file in ``masks/`` or ``results/``; templates
    belong in ``templates/`` or anywhere outside the project.

    Parameters
    ----------
    path : path-like
        The template file to write.
    project : Project
        The open project.

    Raises
    ------
    ExportError
        Saying which file it would replace.
    """
    path = Path(path)
    guard = protected(project)
    folder, guard.folder = guard.folder, None
    problem = guard.problem(path)
    if folder is not None and problem is None:
        resolved = _resolved(path)
        if resolved == folder / "project.json":
            problem = "it is the project file"
        elif any(resolved.is_relative_to(folder / sub) for sub in ("masks", "results")):
            problem = f"it is inside the project's {resolved.relative_to(folder).parts[0]} folder"
    if problem is not None:
        raise ExportError(f"cannot save the template as {path}: {problem}; choose another file")

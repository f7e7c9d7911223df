"""Noticing that another program saved a project since this one loaded it.

The lock keeps two saves from interleaving, but not a lost update: ``herdstudio run``
loads a project, the GUI saves the user's edits, then ``run`` saves its results over
them. So a project loaded from disk remembers what its project.json held; a save into
the same folder first checks the file still holds that (or what this process last saved
there), and refuses otherwise, naming the file, unless ``overwrite_changes`` is given.
Projects built in memory (never loaded) are not checked.
"""

from __future__ import annotations

import hashlib
import weakref
from pathlib import Path

from herdstudio.core.errors import ProjectChangedError
from herdstudio.core.project.model import Project

_KNOWN: weakref.WeakKeyDictionary[Project, tuple[str, str]] = weakref.WeakKeyDictionary()
"""Project -> (resolved project.json path, sha1 of what it held when loaded or saved)."""


def _digest(data: bytes) -> str:
    return hashlib.sha1(data).hexdigest()


def remember(project: Project, file: Path, data: bytes) -> None:
    """Record that ``file`` holds ``data`` as far as ``project`` knows (after a load or save).

    Parameters
    ----------
    project : Project
        The project just loaded or saved.
    file : Path
        Its ``project.json``.
    data : bytes
        The bytes read or written.
    """
    _KNOWN[project] = (str(Path(file).resolve()), _digest(data))


def carry_known(source: Project, target: Project) -> None:
    """Let ``target`` know what ``source`` knows of its file (nothing if it knows nothing).

    A background save writes a detached copy: the copy is checked as the project would
    be, and afterwards the project knows what the copy wrote.

    Parameters
    ----------
    source : Project
        The project (or copy) whose knowledge is carried over.
    target : Project
        Its detached copy (or the project the copy was saved for).
    """
    known = _KNOWN.get(source)
    if known is not None:
        _KNOWN[target] = known


def was_loaded(project: Project) -> bool:
    """Whether ``project`` came from (or was since saved to) a folder on disk by this process.

    Parameters
    ----------
    project : Project

    Returns
    -------
    bool
    """
    return project in _KNOWN


def check_unchanged(project: Project, file: Path) -> None:
    """Raise if another program rewrote ``file`` since ``project`` read it.

    Only a loaded project saved back to the file it came from is checked; a missing file
    counts as unchanged (there is nothing to lose).

    Parameters
    ----------
    project : Project
        The project about to be saved.
    file : Path
        The ``project.json`` it is saved to.

    Raises
    ------
    ProjectChangedError
        When the file's bytes differ from those last read or written.
    """
    known = _KNOWN.get(project)
    if known is None or known[0] != str(Path(file).resolve()):
        return
    try:
        current = _digest(Path(file).read_bytes())
    except OSError:
        return
    if current != known[1]:
        raise ProjectChangedError(
            "was changed by another program since this project was loaded; nothing was "
            "saved (reload the project to get the other program's changes, or save to "
            "another folder to keep both)",
            file=str(file),
        )

"""Typed errors of the headless core.

Every error a user can cause (a bad file, too few snapshots, an empty mask) is a
``HerdstudioError`` whose message says what is wrong and what to do about it; the CLI
prints it as one line and exits with code 2, the GUI shows it in a dialog.
"""

from __future__ import annotations


class HerdstudioError(Exception):
    """Base of every error the user can act on."""


class HerdstudioWarning(UserWarning):
    """Something the user should read that does not stop the work: the CLI prints it as one
    line, the GUI in the status line."""


class Cancelled(HerdstudioError):
    """Raised from a ``progress`` callback to stop long work; nothing is changed."""


class ImageError(HerdstudioError):
    """An image file that cannot be read, or holds no usable image."""


class MaskError(HerdstudioError):
    """A mask that is empty, too small, or otherwise unusable for the method."""


class OrderingError(HerdstudioError):
    """The snapshots cannot be ordered (too few, all identical, bad distance matrix)."""


class TemplateError(HerdstudioError):
    """A skeleton template that is malformed (no root, a cycle, a zero-length bone...)."""


class FitError(HerdstudioError):
    """A skeleton cannot be fitted (bad view axis, empty target...)."""


class LinkError(HerdstudioError):
    """Two views' cycles cannot be linked."""


class ExportError(HerdstudioError):
    """An export cannot be written.

    Parameters
    ----------
    message : str
        What is wrong and what to do.
    files : tuple of str
        The files it refused to replace (if any), for a dialog that lists them.
    """

    def __init__(self, message: str, *, files: tuple[str, ...] = ()):
        self.files = files
        super().__init__(message)


class ProjectError(HerdstudioError):
    """A project folder that cannot be loaded or saved.

    Both ``file`` and ``field`` appear in the message.

    Parameters
    ----------
    message : str
        What is wrong and what to do.
    file : str, optional
        The path of the offending file.
    field : str, optional
        The JSON path inside it (e.g. ``snapshots[3].mask``).
    """

    def __init__(self, message: str, *, file: str | None = None, field: str | None = None):
        self.file = file
        self.field = field
        where = ", ".join(part for part in (file, field and f"field {field}") if part)
        super().__init__(f"{where}: {message}" if where else message)


class ProjectFormatError(ProjectError):
    """project.json is not valid JSON, or a field has the wrong type or range."""


class ProjectVersionError(ProjectError):
    """The project was written by a newer herdstudio (or has an unknown version)."""


class ProjectReferenceError(ProjectError):
    """An id refers to a view or snapshot that does not exist, or ids are duplicated."""


class ProjectFileError(ProjectError):
    """A referenced file is missing, unreadable, or lies outside the project folder."""


class ProjectLockedError(ProjectError):
    """Another process is writing the project (or export) folder; it holds the lock."""


class InputFileError(HerdstudioError):
    """A file herdstudio refuses to read: not a regular file, too large, too deeply nested."""


def printable(text: str) -> str:
    """``text`` with control characters, line breaks and lone surrogates escaped.

    Error messages quote user-named files and names; escaping keeps each message on one line
    that cannot forge another and always encodes.

    Parameters
    ----------
    text : str

    Returns
    -------
    str

    Examples
    --------
    >>> print(printable("a\\nherdstudio: error: x"))
    a\\nherdstudio: error: x
    """
    if text.isprintable():
        return text
    out = []
    for char in text:
        if char.isprintable() or char == " ":
            out.append(char)
        elif char in "\n\t\r":
            out.append({"\n": "\\n", "\t": "\\t", "\r": "\\r"}[char])
        else:
            code = ord(char)
            out.append(f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}")
    return "".join(out)


class ProjectChangedError(ProjectError):
    """project.json was saved by another program after this project was loaded from it."""

"""Reading what a project.json names, safely: strict JSON, paths kept inside the folder,
masks, distance matrices and templates checked as they are read (``load_project``'s files).
"""

from __future__ import annotations

import json
from pathlib import Path, PurePosixPath, PureWindowsPath
from typing import Any

import numpy as np

from herdstudio.core.errors import (
    HerdstudioError,
    InputFileError,
    ProjectError,
    ProjectFileError,
    ProjectFormatError,
)
from herdstudio.core.project.check import template_problem
from herdstudio.core.project.disk.imageio import image_info, load_mask
from herdstudio.core.project.disk.safefile import (
    MAX_JSON_DEPTH,
    NOT_NPY,
    json_depth,
    json_failure,
    load_json_file,
    load_npy,
)

PROJECT_FILE = "project.json"


def message_without_path(error: Exception, path: Path | str) -> str:
    """An error's message without the leading ``PATH: `` (the caller names the file).

    Parameters
    ----------
    error : Exception
        The error whose message is wanted.
    path : Path or str
        The path the message may start with.

    Returns
    -------
    str
    """
    text, prefix = str(error), f"{path}: "
    return text[len(prefix) :] if text.startswith(prefix) else text


def parse_json(raw: bytes, file: str) -> dict[str, Any]:
    """Strict JSON: UTF-8, an object at the top, no duplicate keys, no NaN/Infinity.

    Parameters
    ----------
    raw : bytes
        The content of ``project.json``.
    file : str
        Its path, for the message.

    Returns
    -------
    dict
        The top-level object.

    Raises
    ------
    ProjectFormatError
        For anything else, naming the file.
    """
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ProjectFormatError(f"not UTF-8 text (byte {error.start})", file=file) from None
    depth = json_depth(raw)
    if depth > MAX_JSON_DEPTH:
        message = f"nested {depth} deep; herdstudio reads JSON nested at most {MAX_JSON_DEPTH} deep"
        raise ProjectFormatError(message, file=file)
    try:
        document = json.loads(text, object_pairs_hook=_unique_keys, parse_constant=_no_constant)
    except json.JSONDecodeError as error:
        where = f"line {error.lineno} column {error.colno}"
        message = f"not valid JSON, damaged or truncated? ({error.msg} at {where})"
        raise ProjectFormatError(message, file=file) from None
    except (ValueError, RecursionError) as error:
        raise ProjectFormatError(f"not valid JSON ({json_failure(error)})", file=file) from None
    if not isinstance(document, dict):
        raise ProjectFormatError("must hold a JSON object", file=file)
    return document


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    result = dict(pairs)
    if len(result) != len(pairs):
        seen: set[str] = set()
        duplicate = next(k for k, _ in pairs if k in seen or seen.add(k))
        raise ValueError(f"duplicate key {duplicate!r}")
    return result


def _no_constant(name: str) -> None:
    raise ValueError(f"{name} is not allowed in a project file")


def resolve_inside(folder: Path, relative: str, *, file: str, field: str) -> Path:
    """The file a project-relative path names, refusing anything that leaves ``folder``.

    Parameters
    ----------
    folder : Path
        The project folder.
    relative : str
        A path as stored in ``project.json`` (forward slashes).
    file, field : str
        Where the path was read, for the message.

    Returns
    -------
    Path
        The resolved file, inside ``folder``.

    Raises
    ------
    ProjectFileError
        For an absolute path, ``..``, a backslash, a symlink leading outside, or a missing
        file.
    """
    if not relative or "\x00" in relative or "\\" in relative:
        raise ProjectFileError(f"{relative!r} is not a valid relative path", file=file, field=field)
    pure = PurePosixPath(relative)
    if pure.is_absolute() or PureWindowsPath(relative).drive:
        message = f"{relative!r} is an absolute path; files must lie inside the project folder"
        raise ProjectFileError(message, file=file, field=field)
    if ".." in pure.parts:
        message = f"{relative!r} leads outside the project folder (..)"
        raise ProjectFileError(message, file=file, field=field)
    path = folder / pure
    try:
        inside = path.resolve().is_relative_to(folder.resolve())
    except (OSError, RuntimeError):
        inside = False
    if not inside:
        message = f"{relative!r} is a link to a file outside the project folder"
        raise ProjectFileError(message, file=file, field=field)
    if not path.is_file():
        problem = "is not a regular file" if path.exists() else "does not exist"
        raise ProjectFileError(f"{relative!r} {problem}", file=file, field=field)
    return path


class FolderFiles:
    """``ProjectFiles`` over a project folder, for loading.

    Parameters
    ----------
    folder : Path
        The project folder; masks are read from it once each, however many snapshots name
        them.
    """

    def __init__(self, folder: Path):
        self.folder = folder
        self.file = str(folder / PROJECT_FILE)
        self._masks: dict[str, np.ndarray] = {}  # many snapshots may name one file

    def _path(self, relative: str, field: str) -> Path:
        return resolve_inside(self.folder, relative, file=self.file, field=field)

    def image_size(self, path: str, field: str) -> tuple[int, int]:
        try:
            info = image_info(self._path(path, field))
        except ProjectError:
            raise
        except HerdstudioError as error:
            raise ProjectFileError(str(error), file=self.file, field=field) from None
        return info.width, info.height

    def mask(self, path: str, field: str, shape: tuple[int, int]) -> np.ndarray:
        mask = self._masks.get(path)
        if mask is None:
            mask = self._masks[path] = self._load_mask(path, field)
        if mask.shape != shape:
            message = (
                f"{path} is {mask.shape[1]}x{mask.shape[0]} pixels but the snapshot's bbox "
                f"is {shape[1]}x{shape[0]}"
            )
            raise ProjectFileError(message, file=self.file, field=field)
        return mask

    def _load_mask(self, path: str, field: str) -> np.ndarray:
        try:
            mask = load_mask(self._path(path, field), allow_empty=True)
        except ProjectError:
            raise
        except HerdstudioError as error:
            raise ProjectFileError(str(error), file=self.file, field=field) from None
        mask.flags.writeable = False  # shared by every snapshot naming the file
        return mask

    def matrix(self, path: str, field: str, size: int) -> np.ndarray:
        full = self._path(path, field)
        try:
            matrix = load_npy(full)
        except InputFileError as error:
            reason = (
                message_without_path(error, full).removeprefix(NOT_NPY + " (").removesuffix(")")
            )
            message = f"{path} is not a readable .npy array ({reason})"
            raise ProjectFileError(message, file=self.file, field=field) from None
        return check_matrix(matrix, path, size, file=self.file, field=field)

    def template(self, path: str, field: str) -> None:
        """A project template file must be a bounded, well-formed JSON object."""
        full = self._path(path, field)
        try:
            data = load_json_file(full, what="template file")
        except InputFileError as error:
            raise ProjectFileError(
                message_without_path(error, full), file=self.file, field=field
            ) from None
        problem = template_problem(data)
        if problem:
            raise ProjectFileError(f"{path} {problem}", file=self.file, field=field)


def check_matrix(matrix: Any, path: str, size: int, *, file: str, field: str) -> np.ndarray:
    """A (size, size) real matrix without NaN, as float64.

    Parameters
    ----------
    matrix : ndarray
        The stored matrix, as loaded.
    path : str
        Its file, for the message.
    size : int
        The number of snapshots it must cover.
    file, field : str
        Where it was referenced, for the message.

    Returns
    -------
    (size, size) float64 ndarray

    Raises
    ------
    ProjectFileError
        For a non-float array, another shape, NaN, or negative or asymmetric entries.
    """
    if not isinstance(matrix, np.ndarray) or not np.issubdtype(matrix.dtype, np.floating):
        kind = getattr(matrix, "dtype", type(matrix).__name__)
        raise ProjectFileError(f"{path} holds {kind}, not a float array", file=file, field=field)
    if matrix.shape != (size, size):
        message = f"{path} has shape {matrix.shape}, expected ({size}, {size}) for {size} snapshots"
        raise ProjectFileError(message, file=file, field=field)
    if np.isnan(matrix).any():
        raise ProjectFileError(f"{path} contains NaN", file=file, field=field)
    problem = matrix_problem(matrix)
    if problem:
        raise ProjectFileError(f"{path} {problem}", file=file, field=field)
    return matrix.astype(np.float64, copy=False)


def matrix_problem(matrix: np.ndarray) -> str | None:
    """Why a square distance matrix is unusable (negative or asymmetric entries), or None.

    Parameters
    ----------
    matrix : (N, N) float ndarray

    Returns
    -------
    str or None
        The problem in words, or None when the matrix is usable.
    """
    if (matrix < 0).any():
        return "holds negative distances"
    finite = np.where(np.isfinite(matrix), matrix, 0.0)
    tolerance = 1e-6 * max(float(np.abs(finite).max(initial=0.0)), 1.0)
    unequal = np.abs(finite - finite.T) > tolerance
    if (unequal | (np.isinf(matrix) != np.isinf(matrix.T))).any():
        return "is not symmetric (the distance i->j differs from j->i)"
    return None

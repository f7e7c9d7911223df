"""Reading user-named files defensively: regular files only, sizes and nesting bounded.

A FIFO would block ``open`` forever, a device (``/dev/zero``) never ends, a sparse 4 GB
file or an ``.npy`` header claiming 300000x300000 exhausts memory, and JSON nested
100000 deep overflows the parser's stack. Every reader of a user-named file checks here
first and gets an ``InputFileError`` (or the error class it passes) naming the file.
"""

from __future__ import annotations

import json
import os
import re
import stat
from pathlib import Path
from typing import Any

import numpy as np

from herdstudio.core.errors import HerdstudioError, InputFileError

MAX_JSON_BYTES = 64 << 20
"""Largest JSON file read (project.json, templates, export manifests): 64 MB."""
MAX_JSON_DEPTH = 64
"""Deepest nesting of arrays and objects accepted in a JSON file."""
MAX_NPY_BYTES = 2 << 30
"""Largest array an ``.npy`` file may hold: 2 GB (a 16000x16000 float64 matrix)."""

NOT_NPY = "not a .npy array file"
_STRINGS = re.compile(rb'"(?:[^"\\]|\\.)*"', re.DOTALL)
_BRACKETS = re.compile(rb"[\[\]{}]")


def _size(value: int) -> str:
    for unit in ("bytes", "KB", "MB", "GB", "TB"):
        if value < 1024 or unit == "TB":
            return f"{value:.0f} {unit}" if unit == "bytes" else f"{value:.1f} {unit}"
        value /= 1024
    return f"{value} bytes"  # pragma: no cover


def check_regular_file(
    path: str | os.PathLike[str],
    *,
    limit: int | None = None,
    what: str = "file",
    error: type[HerdstudioError] = InputFileError,
) -> os.stat_result:
    """The ``stat`` of ``path`` if it is a regular file (links followed) no larger than ``limit``.

    Parameters
    ----------
    path : str or os.PathLike
        The file to check.
    limit : int, optional
        The largest size accepted, in bytes; None accepts any size.
    what : str
        What the file is, for the message ("COCO file", "template"...).
    error : type of HerdstudioError
        The error class raised, so a caller gets its own kind (``ProjectFileError``...).

    Returns
    -------
    os.stat_result
        The file's stat, so the caller need not stat it again.

    Raises
    ------
    HerdstudioError
        Of class ``error``, naming the file: missing, a folder, a FIFO, a socket, a device, or
        larger than ``limit``.
    """
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise error(f"{path}: no such {what}") from None
    except OSError as failure:
        raise error(f"{path}: cannot read the {what} ({failure.strerror})") from None
    if stat.S_ISDIR(info.st_mode):
        raise error(f"{path}: is a folder, not a {what}")
    if not stat.S_ISREG(info.st_mode):
        kind = "a FIFO (named pipe)" if stat.S_ISFIFO(info.st_mode) else "a device or socket"
        raise error(f"{path}: is {kind}, not a regular {what}; herdstudio reads only files")
    if limit is not None and info.st_size > limit:
        message = f"{path}: the {what} is {_size(info.st_size)}, over the {_size(limit)} limit"
        raise error(message)
    return info


def read_limited(
    path: str | os.PathLike[str],
    *,
    limit: int = MAX_JSON_BYTES,
    what: str = "file",
    error: type[HerdstudioError] = InputFileError,
) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes (checked before reading).

    Parameters
    ----------
    path, limit, what, error
        As for ``check_regular_file``.

    Returns
    -------
    bytes
        The whole file.
    """
    check_regular_file(path, limit=limit, what=what, error=error)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(path, flags)
    except OSError as failure:
        raise error(f"{path}: cannot read the {what} ({failure.strerror})") from None
    with os.fdopen(fd, "rb") as handle:
        if not stat.S_ISREG(os.fstat(handle.fileno()).st_mode):  # swapped since the stat
            raise error(f"{path}: is not a regular {what}")
        data = handle.read(limit + 1)
    if len(data) > limit:
        raise error(f"{path}: the {what} grew over the {_size(limit)} limit while being read")
    return data


def json_depth(raw: bytes) -> int:
    """The deepest nesting of arrays/objects in JSON bytes (strings skipped), cheaply.

    Parameters
    ----------
    raw : bytes
        JSON text, valid or not.

    Returns
    -------
    int
        0 for a scalar, 1 for a flat list or object, and so on.

    Examples
    --------
    >>> json_depth(b'{"a": [1, [2]], "b": "[[["}')
    3
    """
    depth = deepest = 0
    for match in _BRACKETS.finditer(_STRINGS.sub(b"", raw)):
        if match.group() in (b"[", b"{"):
            depth += 1
            deepest = max(deepest, depth)
        else:
            depth -= 1
    return deepest


def load_json_file(
    path: str | os.PathLike[str],
    *,
    limit: int = MAX_JSON_BYTES,
    what: str = "JSON file",
    error: type[HerdstudioError] = InputFileError,
) -> Any:
    """Parse a JSON file with its size and nesting bounded (``error`` for any failure).

    Parameters
    ----------
    path, limit, what, error
        As for ``check_regular_file``.

    Returns
    -------
    Any
        The parsed document.
    """
    raw = read_limited(path, limit=limit, what=what, error=error)
    return parse_json_bytes(raw, str(path), what=what, error=error)


def parse_json_bytes(
    raw: bytes, name: str, *, what: str = "JSON file", error: type[HerdstudioError] = InputFileError
) -> Any:
    """Strict JSON (UTF-8, no NaN, nesting at most ``MAX_JSON_DEPTH``) from bytes.

    Parameters
    ----------
    raw : bytes
        The JSON text.
    name : str
        The file's name, for the message.
    what, error
        As for ``check_regular_file``.

    Returns
    -------
    Any
        The parsed document.
    """
    depth = json_depth(raw)
    if depth > MAX_JSON_DEPTH:
        raise error(f"{name}: the {what} is nested {depth} deep (at most {MAX_JSON_DEPTH})")
    try:
        return json.loads(raw.decode("utf-8"), parse_constant=_no_constant)
    except UnicodeDecodeError as failure:
        raise error(f"{name}: the {what} is not UTF-8 text (byte {failure.start})") from None
    except (ValueError, RecursionError) as failure:
        raise error(f"{name}: the {what} is not valid JSON ({json_failure(failure)})") from None


def json_failure(failure: Exception) -> str:
    """A JSON parse failure in words (Python's integer-digits limit said plainly).

    Parameters
    ----------
    failure : Exception
        What ``json.loads`` raised.

    Returns
    -------
    str
        One line for a message.
    """
    text = str(failure)
    if "integer string conversion" in text:
        return "a number has more than 4300 digits"
    return text


def _no_constant(name: str) -> None:
    raise ValueError(f"{name} is not allowed")


def load_npy(
    path: str | os.PathLike[str],
    *,
    limit: int = MAX_NPY_BYTES,
    what: str = ".npy array",
    error: type[HerdstudioError] = InputFileError,
) -> np.ndarray:
    """One numeric array from an ``.npy`` file (no pickle), its header checked first.

    The shape the header claims must fit in the file and in ``limit`` bytes, so a forged
    header cannot make numpy allocate more than the file could hold.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.npy`` file.
    limit, what, error
        As for ``check_regular_file``.

    Returns
    -------
    ndarray
        The array, of the dtype and shape in its header.
    """
    info = check_regular_file(path, what=what, error=error)
    try:
        with open(Path(path), "rb") as handle:
            version = np.lib.format.read_magic(handle)
            if version == (1, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_1_0(handle)
            else:
                shape, fortran, dtype = np.lib.format.read_array_header_2_0(handle)
            if dtype.hasobject:
                raise error(f"{path}: the {what} holds Python objects (no pickle is loaded)")
            need = int(np.prod(shape, dtype=object)) * dtype.itemsize
            if need > limit:
                claim = f"claims {_size(need)}, over the {_size(limit)} limit"
                raise error(f"{path}: the {what} {claim}")
            if handle.tell() + need > info.st_size:
                raise error(f"{path}: the {what} is truncated (its header claims shape {shape})")
            handle.seek(0)
            return np.load(handle, allow_pickle=False)
    except HerdstudioError:
        raise
    except (OSError, ValueError, EOFError, TypeError, OverflowError) as failure:
        raise error(f"{path}: {NOT_NPY} ({failure})") from None

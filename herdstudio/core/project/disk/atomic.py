"""Atomic file writes: a crash at any moment leaves either the old file or the new one.

Each writer puts the data in a temporary file in the same folder (so ``os.replace`` is a
rename on one file system), flushes and fsyncs it, renames it over the target, then
fsyncs the folder so the rename itself survives a power cut. On any error the temporary
file is removed and the target is untouched. (Batch writers may skip the per-file
folder fsync and call ``fsync_folder`` once, before the file that refers to the others.)
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from herdstudio.core.errors import HerdstudioError

TEMP_PREFIX = ".herdtmp-"
"""Prefix of the temporary files; a crash may leave one behind, and loaders ignore them."""


def _default_file_mode() -> int:
    """The mode ``open()`` would give a new file (0666 less the umask), read once at import."""
    umask = os.umask(0o022)
    os.umask(umask)
    return 0o666 & ~umask


_NEW_FILE_MODE = _default_file_mode()


def fsync_folder(folder: str | os.PathLike[str]) -> None:
    """Make a rename inside ``folder`` durable (a no-op where folders cannot be opened).

    Parameters
    ----------
    folder : str or os.PathLike
        The folder whose entries were just renamed.
    """
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _atomic_write(
    path: str | os.PathLike[str], write: Callable[[BinaryIO], object], sync_folder: bool
) -> None:
    """Call ``write(handle)`` on a temp file beside ``path``, fsync it, move it into place."""
    path = Path(path)
    folder = path.parent
    try:
        fd, temp_name = tempfile.mkstemp(prefix=TEMP_PREFIX, suffix=".part", dir=folder)
    except OSError as error:  # name the file the caller asked for, not the temp file
        raise OSError(error.errno, error.strerror, str(path)) from None
    try:
        # mkstemp makes the file private (0600); give it the mode a plain write would.
        try:
            mode = path.stat().st_mode & 0o777
        except OSError:
            mode = _NEW_FILE_MODE
        os.chmod(temp_name, mode)
        with os.fdopen(fd, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temp_name, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temp_name)
        raise
    if sync_folder:
        fsync_folder(folder)


def atomic_write_bytes(
    path: str | os.PathLike[str], data: bytes, *, sync_folder: bool = True
) -> None:
    """Write ``data`` to ``path`` atomically (temp file in the same folder, fsync, replace).

    Parameters
    ----------
    path : str or os.PathLike
        The file to write; its folder must exist.
    data : bytes
        The whole new content.
    sync_folder : bool
        False skips the folder fsync, for a caller that writes many files and calls
        ``fsync_folder`` once before the write that depends on them.
    """
    _atomic_write(path, lambda handle: handle.write(data), sync_folder)


def atomic_copy_file(
    source: str | os.PathLike[str], path: str | os.PathLike[str], *, sync_folder: bool = True
) -> None:
    """Copy the file ``source`` to ``path`` atomically, without holding it all in memory.

    Parameters
    ----------
    source : str or os.PathLike
        The file to copy.
    path : str or os.PathLike
        Where the copy goes; replaced only once the copy is complete.
    sync_folder : bool
        As in ``atomic_write_bytes``.
    """
    with open(source, "rb") as src:
        _atomic_write(path, lambda handle: shutil.copyfileobj(src, handle, 1 << 20), sync_folder)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` as UTF-8 to ``path`` atomically (newlines are written as ``\\n``).

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.
    text : str
        The whole new content.
    """
    atomic_write_bytes(path, text.encode("utf-8"))


def dumps_json(obj: Any) -> str:
    """Readable, diff-friendly JSON: sorted keys, indent 2, trailing newline, no NaN.

    Like ``json.dumps(obj, sort_keys=True, indent=2)``, except that a short list of plain
    values (a bbox, a quaternion, a row of ids) stays on one line.

    Parameters
    ----------
    obj : JSON-able value
        Dicts, lists, tuples, str, int, float, bool and None.

    Returns
    -------
    str
        The JSON text, ending with a newline.

    Raises
    ------
    ValueError
        For NaN or an infinity anywhere in ``obj``.

    Examples
    --------
    >>> print(dumps_json({"b": [1, 2], "a": {"x": None}}), end="")
    {
      "a": {
        "x": null
      },
      "b": [1, 2]
    }
    """
    return _dump(obj, 0) + "\n"


def finite_json(obj: Any, *, indent: int | None = None) -> str:
    """``json.dumps`` for printed output, with NaN and infinities as strings.

    They become ``"nan"``, ``"inf"`` and ``"-inf"`` (as in project files), so the text is
    valid JSON that any parser reads.

    Parameters
    ----------
    obj : JSON-able value
        As for ``json.dumps``; floats may be non-finite.
    indent : int, optional
        As for ``json.dumps``.

    Returns
    -------
    str
        Strict JSON text.

    Examples
    --------
    >>> finite_json({"cost": float("nan"), "shift": 3})
    '{"cost": "nan", "shift": 3}'
    """
    return json.dumps(_finite(obj), indent=indent, allow_nan=False)


def _finite(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


_LINE = 100
_SCALARS = (str, int, float, type(None))


def _dump(obj: Any, level: int) -> str:
    pad, inner = "  " * level, "  " * (level + 1)
    if isinstance(obj, dict):
        if not obj:
            return "{}"
        items = sorted(((_key(k), v) for k, v in obj.items()), key=lambda item: item[0])
        body = ",\n".join(f"{inner}{_scalar(k)}: {_dump(v, level + 1)}" for k, v in items)
        return f"{{\n{body}\n{pad}}}"
    if isinstance(obj, list | tuple):
        if not obj:
            return "[]"
        if all(isinstance(v, _SCALARS) for v in obj):
            line = "[" + ", ".join(_scalar(v) for v in obj) + "]"
            if len(inner) + len(line) <= _LINE:
                return line
        body = ",\n".join(f"{inner}{_dump(v, level + 1)}" for v in obj)
        return f"[\n{body}\n{pad}]"
    return _scalar(obj)


def _scalar(value: Any) -> str:
    return json.dumps(value, allow_nan=False, ensure_ascii=False)


def _key(key: Any) -> str:
    """A JSON object key as ``json.dumps`` spells it (str, or a number, bool or None)."""
    if isinstance(key, str):
        return key
    if isinstance(key, _SCALARS):
        return _scalar(key)
    raise TypeError(f"keys must be str, int, float, bool or None, not {type(key).__name__}")


def atomic_write_json(path: str | os.PathLike[str], obj: Any) -> None:
    """Write ``obj`` as JSON (see ``dumps_json``) to ``path`` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.
    obj : JSON-able value
        The document.

    Raises
    ------
    ValueError
        For NaN or infinities, before anything is written.
    TypeError
        For values JSON cannot hold, before anything is written.
    """
    atomic_write_text(path, dumps_json(obj))


def encode_png(array: np.ndarray) -> bytes:
    """PNG bytes of a uint8 image; a bool array is written as 0/255 gray.

    Parameters
    ----------
    array : (H, W) or (H, W, 3) or (H, W, 4) uint8 or (H, W) bool ndarray
        Gray, RGB or RGBA.

    Returns
    -------
    bytes
        The encoded PNG.

    Raises
    ------
    HerdstudioError
        For another dtype or shape, or an empty image.
    """
    import cv2

    array = np.asarray(array)
    if array.dtype == bool:
        array = array.astype(np.uint8) * 255
    if array.dtype != np.uint8:
        raise HerdstudioError(f"cannot write a PNG from a {array.dtype} array (uint8 expected)")
    if array.ndim == 3 and array.shape[2] == 3:
        array = cv2.cvtColor(array, cv2.COLOR_RGB2BGR)
    elif array.ndim == 3 and array.shape[2] == 4:
        array = cv2.cvtColor(array, cv2.COLOR_RGBA2BGRA)
    elif array.ndim != 2:
        raise HerdstudioError(f"cannot write a PNG from an array of shape {array.shape}")
    if 0 in array.shape:
        raise HerdstudioError(f"cannot write an empty image of shape {array.shape} as PNG")
    ok, buffer = cv2.imencode(".png", np.ascontiguousarray(array))
    if not ok:
        raise HerdstudioError(f"PNG encoding failed for an array of shape {array.shape}")
    return buffer.tobytes()


def atomic_save_png(
    path: str | os.PathLike[str], array: np.ndarray, *, sync_folder: bool = True
) -> None:
    """Encode ``array`` as PNG in memory (see ``encode_png``) and write it atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.
    array : (H, W), (H, W, 3) or (H, W, 4) uint8 or (H, W) bool ndarray
        The image.
    sync_folder : bool
        As in ``atomic_write_bytes``.
    """
    atomic_write_bytes(path, encode_png(array), sync_folder=sync_folder)


def atomic_save_npy(
    path: str | os.PathLike[str], array: np.ndarray, *, sync_folder: bool = True
) -> None:
    """Save a numeric array as ``.npy`` (no pickle) atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.
    array : ndarray
        Any numeric dtype and shape.
    sync_folder : bool
        As in ``atomic_write_bytes``.

    Raises
    ------
    HerdstudioError
        For an object array (it would need pickle).
    """
    array = np.asarray(array)
    if array.dtype == object:
        raise HerdstudioError("object arrays cannot be saved (no pickle in herdstudio files)")
    buffer = io.BytesIO()
    np.save(buffer, array, allow_pickle=False)
    atomic_write_bytes(path, buffer.getvalue(), sync_folder=sync_folder)

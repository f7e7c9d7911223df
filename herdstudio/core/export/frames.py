"""The frame files of an export: safe file stems per view, the frames' names and their PNGs.

Views reach file names only through ``file_stems`` (safe characters, unique); a user's
file-name pattern is checked before any file is named.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

from herdstudio.core.animate.sprite_set import SpriteSet
from herdstudio.core.errors import ExportError
from herdstudio.core.project.disk.atomic import encode_png


def file_stems(views: Sequence[str]) -> dict[str, str]:
    """A safe, unique file-name stem per view id (letters, digits, ``-`` and ``_``).

    >>> file_stems(["side view", "side_view", "ü"])
    {'side view': 'side_view', 'side_view': 'side_view-2', 'ü': 'view'}

    Parameters
    ----------
    views : sequence of str
        View ids, in order (a later clash gets ``-2``, ``-3``, ...).

    Returns
    -------
    dict of str to str
        View id to stem; no two stems equal ignoring case.
    """
    stems: dict[str, str] = {}
    used: set[str] = set()
    for view in views:
        stem = re.sub(r"[^A-Za-z0-9_-]+", "_", view).strip("_") or "view"
        candidate, n = stem, 2
        while candidate.lower() in used:
            candidate, n = f"{stem}-{n}", n + 1
        used.add(candidate.lower())
        stems[view] = candidate
    return stems


def frame_paths(
    sprite_sets: Mapping[str, SpriteSet],
    stems: Mapping[str, str],
    pattern: str | None = None,
) -> dict[str, list[str]]:
    """``frames/<stem>_<NN>.png`` per view, NN the cycle index (at least two digits).

    Parameters
    ----------
    sprite_sets : mapping of str to SpriteSet
        Each view's sprites in cycle order.
    stems : mapping of str to str
        View id to file stem (``file_stems``).
    pattern : str, optional
        ``frames/`` + ``pattern`` formatted with ``view`` (the stem), ``index`` (from 0)
        and ``frame`` (from 1) instead, e.g. ``"{view}-{frame:03d}"`` (".png" is added).

    Returns
    -------
    dict of str to list of str
        Per view, one relative path per frame.

    Raises
    ------
    ExportError
        A pattern that is not valid, names a file with other characters, or gives two
        frames the same name.
    """
    out = {}
    for view, sprites in sprite_sets.items():
        digits = max(2, len(str(len(sprites.sprites) - 1)))
        out[view] = [
            f"frames/{stems[view]}_{i:0{digits}d}.png"
            if pattern is None
            else _patterned(pattern, stems[view], i)
            for i in range(len(sprites.sprites))
        ]
    names = [name.lower() for paths in out.values() for name in paths]
    if len(set(names)) != len(names):
        raise ExportError(
            f"the frame file pattern {pattern!r} gives two frames the same name; "
            "use {index} or {frame} (and {view} with two views)"
        )
    return out


def _patterned(pattern: str, stem: str, index: int) -> str:
    """One frame's file name from a user's pattern; a bad pattern is an ``ExportError``."""
    try:
        name = pattern.format(view=stem, index=index, frame=index + 1)
    except (KeyError, IndexError, ValueError) as error:
        raise ExportError(
            f"the frame file pattern {pattern!r} is not valid ({error}); use {{view}}, "
            "{index} or {frame}, e.g. {view}_{index:02d}"
        ) from None
    if not re.fullmatch(r"[A-Za-z0-9_. -]+", name) or name.startswith("."):
        raise ExportError(
            f"the frame file pattern {pattern!r} gives the name {name!r}: use letters, "
            "digits, '-', '_', '.' and spaces only"
        )
    return f"frames/{name}" + ("" if name.lower().endswith(".png") else ".png")


def frame_files(
    sprite_sets: Mapping[str, SpriteSet],
    stems: Mapping[str, str],
    pattern: str | None = None,
) -> dict[str, bytes]:
    """The PNG bytes of every frame, keyed by relative path.

    Parameters
    ----------
    sprite_sets : mapping of str to SpriteSet
        Each view's sprites in cycle order.
    stems, pattern
        As for ``frame_paths``.

    Returns
    -------
    dict of str to bytes
    """
    paths = frame_paths(sprite_sets, stems, pattern)
    return {
        path: encode_png(sprite.rgba)
        for view, sprites in sprite_sets.items()
        for path, sprite in zip(paths[view], sprites.sprites, strict=True)
    }

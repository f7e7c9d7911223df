"""The sprite sheet: ``sprites.png`` plus Aseprite-style JSON (hash form), one tag per view.

Layout of ``sprites.json`` (what Aseprite's ``--format json-hash --list-tags`` writes):
``frames`` is an object keyed ``"0"``, ``"1"``, ... (Aseprite's default ``{frame}`` name,
which is how Phaser 3's ``createFromAseprite`` looks frames up), each with ``frame``,
``rotated``, ``trimmed``, ``spriteSourceSize``, ``sourceSize``, ``duration`` (ms) and a
normalised ``pivot`` (the view's anchor: feet or skeleton root; Phaser and TexturePacker
readers use it as the sprite's origin). ``meta`` holds ``app``, ``version``, ``image``,
``format``, ``size``, ``scale``, ``frameTags`` (``name`` = the view id, ``from``/``to``
inclusive, ``direction`` ``pingpong`` for a half cycle, ``forward`` otherwise), and one
Aseprite ``slices`` entry per view carrying the pivot.

Frames are trimmed to their opaque pixels (``spriteSourceSize`` says where they sit in the
view's canvas, ``sourceSize`` is the canvas, the same for all frames of a view). Where a
view's synced sequence cannot be a plain ping-pong or loop of its cycle (a link that
starts it mid-cycle), its tag lists one period of frames explicitly, ``forward``; frames
shown twice then share one rectangle of the sheet.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from herdstudio import __version__
from herdstudio.core.animate.playback import Playback
from herdstudio.core.animate.sprite_set import SpriteSet
from herdstudio.core.errors import ExportError

MAX_SHEET_WIDTH = 4096
"""Widest sheet written (WebGL's guaranteed texture size); rows wrap beyond it."""


@dataclass(frozen=True, slots=True)
class TagPlan:
    """What one view's tag plays.

    Parameters
    ----------
    view : str
        The view id (the tag's name).
    frames : tuple of int
        Frame indices (cycle order) in tag order.
    durations_ms : tuple of int
        Each entry's duration, its frame's hold included.
    direction : {"pingpong", "forward"}
        Aseprite's tag direction.
    """

    view: str
    frames: tuple[int, ...]
    durations_ms: tuple[int, ...]
    direction: str

    def period_frames(self) -> tuple[int, ...]:
        """The indices one period plays (the ping-pong unrolled)."""
        if self.direction == "pingpong" and len(self.frames) >= 3:
            return self.frames + self.frames[-2:0:-1]
        return self.frames

    def period_durations(self) -> tuple[int, ...]:
        """The ms of each entry of ``period_frames``."""
        if self.direction == "pingpong" and len(self.frames) >= 3:
            return self.durations_ms + self.durations_ms[-2:0:-1]
        return self.durations_ms


def plan_tag(playback: Playback, view: str) -> TagPlan:
    """The tag of ``view``: a plain ping-pong where the synced sequence allows, else explicit.

    Parameters
    ----------
    playback : Playback
        Its synced sequence and step durations (holds included) for ``view``.
    view : str
        A view id of the playback.

    Returns
    -------
    TagPlan
    """
    seq = playback.sequence(view)
    durations = playback.frame_durations_ms(view)
    track = next(t for t in playback.tracks if t.view == view)
    n = len(track.frames)
    if len(seq) > n:  # ping-pong: 0..n-1..1 from some start
        forward = tuple(range(n)) + tuple(range(n - 2, 0, -1))
        backward = tuple(range(n - 1, -1, -1)) + tuple(range(1, n - 1))
        if seq == forward:
            return TagPlan(view, tuple(range(n)), tuple(durations[:n]), "pingpong")
        if seq == backward:
            return TagPlan(view, tuple(range(n - 1, -1, -1)), tuple(durations[:n]), "pingpong")
    return TagPlan(view, tuple(seq), tuple(durations), "forward")


@dataclass(frozen=True, slots=True)
class SheetFrame:
    """One frame entry of the sheet.

    Parameters
    ----------
    key : str
        Its key in the JSON (``"0"``, ``"1"``, ...).
    view : str
        The view id.
    index : int
        The frame's cycle index.
    rect : (x, y, w, h) tuple of int
        Where it is in the sheet.
    offset : (x, y) tuple of int
        Where the trimmed frame sits on the view's canvas.
    source_size : (w, h) tuple of int
        The view's canvas.
    duration_ms : int
        How long the entry shows.
    """

    key: str
    view: str
    index: int
    rect: tuple[int, int, int, int]
    offset: tuple[int, int]
    source_size: tuple[int, int]
    duration_ms: int


@dataclass(frozen=True, slots=True, eq=False)
class Sheet:
    """The packed sheet and what it holds.

    Parameters
    ----------
    image : (H, W, 4) uint8 ndarray
        The sheet, RGBA.
    frames : tuple of SheetFrame
        The entries, in JSON order.
    tags : tuple of TagPlan
        One per view.
    pivots : mapping of str to (float, float)
        Each view's anchor as a fraction of its canvas.
    """

    image: np.ndarray
    frames: tuple[SheetFrame, ...]
    tags: tuple[TagPlan, ...]
    pivots: Mapping[str, tuple[float, float]]


def trim_box(rgba: np.ndarray) -> tuple[int, int, int, int]:
    """The box of the pixels with alpha > 0; a 1x1 box for a fully transparent image.

    Parameters
    ----------
    rgba : (h, w, 4) uint8 ndarray

    Returns
    -------
    (x, y, w, h) tuple of int
    """
    ys, xs = np.nonzero(rgba[..., 3])
    if xs.size == 0:
        return 0, 0, 1, 1
    return int(xs.min()), int(ys.min()), int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1)


def pack_sheet(
    sprite_sets: Mapping[str, SpriteSet],
    playback: Playback,
    *,
    trim: bool = True,
    padding: int = 2,
    max_width: int = MAX_SHEET_WIDTH,
    columns: int | None = None,
) -> Sheet:
    """Pack every view's sprites (shelf packing, one shelf run per view) into one sheet,
    or, with ``columns``, into a grid of equal cells, ``columns`` to a row.

    Parameters
    ----------
    sprite_sets : mapping of str to SpriteSet
        Each view's sprites, RGBA (h, w, 4) uint8 on the view's canvas.
    playback : Playback
        Which frames each view plays, and in which order.
    trim : bool
        Cut each sprite to its pixels with alpha > 0 (the offset is kept in the JSON).
    padding : int
        Transparent pixels between sprites.
    max_width : int
        The sheet's widest row, in pixels.
    columns : int, optional
        A grid instead of packing: every cell as large as the largest frame, ``columns``
        cells per row, each view starting a new row.

    Returns
    -------
    Sheet
        The packed (H, W, 4) uint8 RGBA image, and per frame its ``rect`` (x, y, w, h) in
        the sheet from the top-left, its trim ``offset`` and ``source_size`` on the canvas.
    """
    missing = [v for v in playback.views if v not in sprite_sets]
    if missing:
        raise ExportError(f"no sprites for view(s) {missing}")
    boxes = {
        (view, i): trim_box(s.rgba) if trim else (0, 0, *sprite_sets[view].size)
        for view in playback.views
        for i, s in enumerate(sprite_sets[view].sprites)
    }
    if columns is not None:
        placed = _grid(playback.views, boxes, padding=padding, columns=columns)
    else:
        placed = _shelves(playback.views, boxes, padding=padding, max_width=max_width)
    height = max(y + h for _, y, _, h in placed.values())
    width = max(x + w for x, _, w, _ in placed.values())
    image = np.zeros((height, width, 4), np.uint8)
    for (view, index), (px, py, w, h) in placed.items():
        ox, oy = boxes[view, index][:2]
        rgba = sprite_sets[view].sprites[index].rgba
        image[py : py + h, px : px + w] = rgba[oy : oy + h, ox : ox + w]
    tags = tuple(plan_tag(playback, view) for view in playback.views)
    frames = []
    for tag in tags:
        for index, duration in zip(tag.frames, tag.durations_ms, strict=True):
            box = boxes[tag.view, index]
            size = sprite_sets[tag.view].size
            frame = SheetFrame(
                str(len(frames)), tag.view, index, placed[tag.view, index], box[:2], size, duration
            )
            frames.append(frame)
    pivots = {}
    for view in playback.views:
        (w, h), (ax, ay) = sprite_sets[view].size, sprite_sets[view].anchor_xy
        pivots[view] = (ax / w, ay / h)
    return Sheet(image, tuple(frames), tags, pivots)


def _shelves(
    views: tuple[str, ...],
    boxes: Mapping[tuple[str, int], tuple[int, int, int, int]],
    *,
    padding: int,
    max_width: int,
) -> dict[tuple[str, int], tuple[int, int, int, int]]:
    """Sheet rectangles: left to right, a new shelf per view and wherever a row is full."""
    placed = {}
    x = y = shelf_h = 0
    for view in views:
        if shelf_h:
            x, y, shelf_h = 0, y + shelf_h + padding, 0
        for key in [k for k in boxes if k[0] == view]:
            w, h = boxes[key][2:]
            if w > max_width:
                raise ExportError(f"a frame of view {view!r} is wider than {max_width} px")
            if x and x + w > max_width:
                x, y, shelf_h = 0, y + shelf_h + padding, 0
            placed[key] = (x, y, w, h)
            shelf_h = max(shelf_h, h)
            x += w + padding
    return placed


def _grid(
    views: tuple[str, ...],
    boxes: Mapping[tuple[str, int], tuple[int, int, int, int]],
    *,
    padding: int,
    columns: int,
) -> dict[tuple[str, int], tuple[int, int, int, int]]:
    """Sheet rectangles in a grid of equal cells, ``columns`` per row, a new row per view."""
    if columns < 1:
        raise ExportError(f"a sheet grid needs at least 1 column, not {columns}")
    cell_w = max(b[2] for b in boxes.values()) + padding
    cell_h = max(b[3] for b in boxes.values()) + padding
    placed, row = {}, 0
    for view in views:
        keys = [k for k in boxes if k[0] == view]
        for n, key in enumerate(keys):
            w, h = boxes[key][2:]
            placed[key] = ((n % columns) * cell_w, (row + n // columns) * cell_h, w, h)
        row += -(-len(keys) // columns)
    return placed


def sheet_json(
    sheet: Sheet, sprite_sets: Mapping[str, SpriteSet], *, image_name: str = "sprites.png"
) -> dict:
    """The Aseprite json-hash document of a packed sheet (see the module docstring).

    Parameters
    ----------
    sheet : Sheet
        From ``pack_sheet``; each entry's ``duration`` is its ``duration_ms``.
    sprite_sets : mapping of str to SpriteSet
        Each view's canvas size and anchor (the pivot slices).
    image_name : str
        The sheet's file name in ``meta.image``.

    Returns
    -------
    dict
        ``{"frames": {...}, "meta": {...}}``, JSON-able.
    """
    frames = {}
    for f in sheet.frames:
        x, y, w, h = f.rect
        frames[f.key] = {
            "frame": {"x": x, "y": y, "w": w, "h": h},
            "rotated": False,
            "trimmed": (f.offset, (w, h)) != ((0, 0), f.source_size),
            "spriteSourceSize": {"x": f.offset[0], "y": f.offset[1], "w": w, "h": h},
            "sourceSize": {"w": f.source_size[0], "h": f.source_size[1]},
            "duration": f.duration_ms,
            "pivot": {
                "x": round(sheet.pivots[f.view][0], 6),
                "y": round(sheet.pivots[f.view][1], 6),
            },
        }
    tags, slices, start = [], [], 0
    for tag in sheet.tags:
        end = start + len(tag.frames) - 1
        tags.append({"name": tag.view, "from": start, "to": end, "direction": tag.direction})
        width, height = sprite_sets[tag.view].size
        ax, ay = sprite_sets[tag.view].anchor_xy
        slices.append(
            {
                "name": f"{tag.view} pivot",
                "color": "#0000ffff",
                "keys": [
                    {
                        "frame": start,
                        "bounds": {"x": 0, "y": 0, "w": width, "h": height},
                        "pivot": {"x": int(round(ax)), "y": int(round(ay))},
                    }
                ],
            }
        )
        start = end + 1
    height, width = sheet.image.shape[:2]
    meta = {
        "app": "herdstudio",
        "version": __version__,
        "image": image_name,
        "format": "RGBA8888",
        "size": {"w": width, "h": height},
        "scale": "1",
        "frameTags": tags,
        "layers": [{"name": "Layer 1", "opacity": 255, "blendMode": "normal"}],
        "slices": slices,
    }
    return {"frames": frames, "meta": meta}

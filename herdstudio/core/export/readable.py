"""Readable output: one view's sprites trimmed, scaled and padded alike (``--scale``,
``--min-height``, ``--padding``, ``--trim``), the anchor and fit transforms following.

Pixel art keeps square pixels with ``"nearest"``; ``"smooth"`` resamples premultiplied
colour so the edges do not darken. Sizes that would not fit in memory are refused first.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Literal

import cv2
import numpy as np

from herdstudio.core.animate.sprite_set import SpriteSet
from herdstudio.core.errors import ExportError

Resample = Literal["nearest", "smooth"]
RESAMPLES = ("nearest", "smooth")

MAX_FRAMES_BYTES = 1 << 30
"""Largest RGBA frames of one view a readable export makes (1 GB: the sheet, the previews
and their encodings hold a few copies)."""
MAX_FRAME_SIDE = 16384
"""Longest side of an exported frame (OpenCV's PNG writer and browsers cap images)."""


def readable_sprites(
    sprites: SpriteSet,
    *,
    scale: float | None = None,
    resample: Resample = "nearest",
    min_height: int | None = None,
    padding: int = 0,
    trim: bool = False,
) -> SpriteSet:
    """One view's sprites trimmed, scaled and padded alike (the anchor follows).

    ``trim`` crops every frame to the union of the frames' opaque pixels; ``scale``
    multiplies the size (``"nearest"``: pixel art, an integer factor keeps every pixel
    square; ``"smooth"``: a premultiplied cubic or area resampling); ``min_height``
    scales a small herd up until the frames are at least that tall (rounded up to an
    integer factor with ``"nearest"``); ``padding`` adds transparent pixels around.

    Parameters
    ----------
    sprites : SpriteSet
        One view's sprites, RGBA (h, w, 4) uint8 on one canvas.
    scale : float, optional
        Above 0, at most 64.
    resample : {"nearest", "smooth"}
    min_height : int, optional
        At least 1 pixel.
    padding : int
        Pixels on every side, 0 or more.
    trim : bool

    Returns
    -------
    SpriteSet
        The new frames, with the anchor, scale and fit transforms moved to match.

    Raises
    ------
    ExportError
        An unknown resampling, a bad scale, padding or height, or frames that would not
        fit in ``MAX_FRAMES_BYTES`` or ``MAX_FRAME_SIDE``.
    """
    if resample not in RESAMPLES:
        raise ExportError(f"unknown resampling {resample!r}; use one of {', '.join(RESAMPLES)}")
    if scale is not None and not 0 < scale <= 64:
        raise ExportError(f"the export scale must be above 0 and at most 64, not {scale}")
    if padding < 0 or (min_height is not None and min_height < 1):
        raise ExportError("padding must be 0 or more and the minimum height at least 1 px")
    out = _trimmed(sprites) if trim else sprites
    factor = float(scale) if scale is not None else 1.0
    height = out.size[1]
    if min_height is not None and height * factor < min_height:
        factor = min_height / height
        if resample == "nearest":
            factor = float(np.ceil(factor - 1e-9))
    _check_readable_size(out, factor, padding)
    if factor != 1.0:
        out = _scaled(out, factor, resample)
    return _padded(out, padding) if padding else out


def _check_readable_size(sprites: SpriteSet, factor: float, padding: int) -> None:
    """Refuse, before any pixel is made, a scale or padding whose frames would not fit in
    memory (or in a PNG OpenCV can encode), saying how much they would need."""
    width, height = (int(np.ceil(side * factor)) + 2 * padding for side in sprites.size)
    need = width * height * 4 * len(sprites.sprites)
    if need > MAX_FRAMES_BYTES or max(width, height) > MAX_FRAME_SIDE:
        raise ExportError(
            f"the export's frames would be {width}x{height} px; {len(sprites.sprites)} of them "
            f"need {need / 2**30:.1f} GB (at most {MAX_FRAMES_BYTES / 2**30:.0f} GB, "
            f"{MAX_FRAME_SIDE} px a side): choose a smaller scale, minimum height or padding"
        )


def _shifted(sprites: SpriteSet, frames: list[np.ndarray], dx: float, dy: float, k: float):
    """The set with new frame images, the anchor and transforms moved by (dx, dy) after
    scaling by ``k``."""
    new = []
    for sprite, rgba in zip(sprites.sprites, frames, strict=True):
        transform = sprite.transform
        if transform is not None:
            s, tx, ty, mirrored = transform
            transform = (s * k, tx * k + dx, ty * k + dy, mirrored)
        new.append(replace(sprite, rgba=rgba, transform=transform))
    ax, ay = sprites.anchor_xy
    anchor = (round(ax * k + dx, 3), round(ay * k + dy, 3))
    return replace(sprites, sprites=tuple(new), anchor_xy=anchor, scale=sprites.scale * k)


def _trimmed(sprites: SpriteSet) -> SpriteSet:
    """Every frame cropped to the union of the frames' opaque pixels."""
    union = np.zeros(sprites.sprites[0].rgba.shape[:2], bool)
    for sprite in sprites.sprites:
        union |= sprite.rgba[..., 3] > 0
    if not union.any():
        return sprites
    rows, cols = np.nonzero(union)
    y0, y1, x0, x1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
    frames = [np.ascontiguousarray(s.rgba[y0:y1, x0:x1]) for s in sprites.sprites]
    return _shifted(sprites, frames, -float(x0), -float(y0), 1.0)


def _scaled(sprites: SpriteSet, factor: float, resample: Resample) -> SpriteSet:
    """Every frame resized by ``factor`` (premultiplied when smooth)."""
    h, w = sprites.sprites[0].rgba.shape[:2]
    size = (max(1, round(w * factor)), max(1, round(h * factor)))
    frames = []
    for sprite in sprites.sprites:
        if resample == "nearest":
            frames.append(cv2.resize(sprite.rgba, size, interpolation=cv2.INTER_NEAREST))
            continue
        f = sprite.rgba.astype(np.float32) / 255.0
        f[..., :3] *= f[..., 3:]
        method = cv2.INTER_CUBIC if factor > 1 else cv2.INTER_AREA
        f = np.clip(cv2.resize(f, size, interpolation=method), 0.0, 1.0)
        alpha = f[..., 3:]
        color = np.divide(f[..., :3], alpha, out=np.zeros_like(f[..., :3]), where=alpha > 1e-4)
        frames.append(np.round(np.dstack([np.clip(color, 0, 1), alpha]) * 255).astype(np.uint8))
    return _shifted(sprites, frames, 0.0, 0.0, size[0] / w)


def _padded(sprites: SpriteSet, padding: int) -> SpriteSet:
    """Every frame with ``padding`` transparent pixels on each side."""
    pad = ((padding, padding), (padding, padding), (0, 0))
    frames = [np.pad(s.rgba, pad) for s in sprites.sprites]
    return _shifted(sprites, frames, float(padding), float(padding), 1.0)

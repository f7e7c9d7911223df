"""The animated previews (GIF, APNG) and the Godot ``SpriteFrames`` resource of an export.

Each function returns the bytes or text of one output file; ``export.export_project``
writes them. Every name from the project in the Godot resource goes through
``godot_string``.
"""

from __future__ import annotations

import io
import json
from collections.abc import Mapping, Sequence

import numpy as np
from PIL import Image

from herdstudio.core.animate.playback import Playback
from herdstudio.core.animate.sprite_set import SpriteSet
from herdstudio.core.export.sheet import Sheet

PREVIEW_GAP = 8
"""Pixels between views side by side in the previews."""
GIF_BACKGROUND = (255, 255, 255)
"""GIF has no partial transparency: its frames are composited on this colour."""
GIF_PALETTE_SAMPLE = 120_000
"""Pixels sampled (evenly, from all frames) to choose the GIF's shared palette."""


# -- previews ----------------------------------------------------------------------------


def preview_frames(
    sprite_sets: Mapping[str, SpriteSet], playback: Playback
) -> tuple[list[np.ndarray], list[float]]:
    """One period of all views side by side: an image at each change of any view's frame.

    Parameters
    ----------
    sprite_sets : mapping of str to SpriteSet
        Each view's sprites in cycle order.
    playback : Playback
        The timing (held frames last their holds).

    Returns
    -------
    images : list of (H, W, 4) uint8 ndarray
        RGBA, the views left to right ``PREVIEW_GAP`` apart.
    durations : list of float
        Each image's milliseconds; they add up to the period.
    """
    views = playback.views
    sizes = [sprite_sets[v].size for v in views]
    width = sum(w for w, _ in sizes) + PREVIEW_GAP * (len(views) - 1)
    height = max(h for _, h in sizes)
    times = playback.change_times() + [playback.period]
    images = []
    for t in times[:-1]:
        ref = playback.frame_at(t + 1e-7)
        canvas = np.zeros((height, width, 4), np.uint8)
        x = 0
        for view, (w, h) in zip(views, sizes, strict=True):
            y = (height - h) // 2
            canvas[y : y + h, x : x + w] = sprite_sets[view].sprites[ref.views[view].index].rgba
            x += w + PREVIEW_GAP
        images.append(canvas)
    durations = [1000.0 * (b - a) for a, b in zip(times, times[1:], strict=False)]
    return images, durations


def rounded_durations(durations_ms: Sequence[float], unit: int) -> list[int]:
    """Durations rounded to multiples of ``unit`` ms, cumulatively (the total is kept).

    >>> rounded_durations([33.3, 33.3, 33.4], 10)
    [30, 40, 30]

    Parameters
    ----------
    durations_ms : sequence of float
    unit : int
        The format's time unit (10 ms for GIF, 1 for APNG).

    Returns
    -------
    list of int
        Each at least ``unit``.
    """
    edges = np.concatenate([[0.0], np.cumsum(durations_ms)])
    rounded = [unit * round(e / unit) for e in edges]
    return [max(unit, b - a) for a, b in zip(rounded, rounded[1:], strict=False)]


def encode_gif(images: Sequence[np.ndarray], durations_ms: Sequence[float]) -> bytes:
    """An endlessly looping GIF (frames composited on ``GIF_BACKGROUND``, 10 ms units).

    All frames share one 255-colour palette (median cut over a sample of every frame), so
    colours do not flicker from frame to frame; frames are then dithered onto it.

    Parameters
    ----------
    images : sequence of (H, W, 4) uint8 ndarray
        RGBA frames, all one size.
    durations_ms : sequence of float
        Each frame's milliseconds (``rounded_durations`` to 10 ms).

    Returns
    -------
    bytes
    """
    rgbs = []
    for rgba in images:
        alpha = rgba[..., 3:].astype(np.float32) / 255.0
        rgb = rgba[..., :3] * alpha + np.array(GIF_BACKGROUND, np.float32) * (1.0 - alpha)
        rgbs.append(np.round(rgb).astype(np.uint8))
    mosaic = np.vstack(rgbs)
    stride = max(1, int(np.sqrt(mosaic.shape[0] * mosaic.shape[1] / GIF_PALETTE_SAMPLE)))
    palette = Image.fromarray(np.ascontiguousarray(mosaic[::stride, ::stride])).quantize(
        colors=255, method=Image.Quantize.MEDIANCUT
    )
    frames = [Image.fromarray(rgb).quantize(palette=palette) for rgb in rgbs]
    buffer = io.BytesIO()
    frames[0].save(
        buffer,
        format="GIF",
        save_all=True,
        append_images=frames[1:],
        duration=rounded_durations(durations_ms, 10),
        loop=0,
        disposal=1,
        optimize=False,
    )
    return buffer.getvalue()


def encode_apng(images: Sequence[np.ndarray], durations_ms: Sequence[float]) -> bytes:
    """An endlessly looping APNG with full alpha (each frame replaces the last).

    Parameters
    ----------
    images, durations_ms
        As for ``encode_gif`` (whole milliseconds).

    Returns
    -------
    bytes
    """
    frames = [Image.fromarray(rgba, mode="RGBA") for rgba in images]
    buffer = io.BytesIO()
    frames[0].save(
        buffer,
        format="PNG",
        save_all=True,
        append_images=frames[1:],
        duration=rounded_durations(durations_ms, 1),
        loop=0,
        disposal=1,  # APNG_DISPOSE_OP_BACKGROUND: clear to transparent
        blend=0,  # APNG_BLEND_OP_SOURCE: no blending over the previous frame
    )
    return buffer.getvalue()


# -- Godot -------------------------------------------------------------------------------


def godot_string(text: str) -> str:
    """A Godot text-resource string literal (quotes, backslashes, control characters escaped).

    Parameters
    ----------
    text : str

    Returns
    -------
    str
    """
    return json.dumps(text, ensure_ascii=False)


def godot_sprite_frames(sheet: Sheet, playback: Playback, *, image: str = "sprites.png") -> str:
    """A Godot 4 ``SpriteFrames`` resource: one animation per view over ``sprites.png``.

    Godot has no ping-pong animations, so a ping-pong tag is unrolled over one period.
    Each frame's relative ``duration`` is its hold (1 unless held) at the view's step rate.
    Trimmed frames keep their place in the canvas through ``AtlasTexture.margin``; the
    pivot is in ``poses.json`` (``AnimatedSprite2D.offset = (w/2 - x, h/2 - y)`` puts it
    at the node's origin).

    Parameters
    ----------
    sheet : Sheet
        The packed sheet and its tags.
    playback : Playback
        Each view's step rate (the animation's ``speed``) and period.
    image : str
        The sheet's path in the resource.

    Returns
    -------
    str
        The ``.tres`` text.
    """
    rects = {(f.view, f.index): f for f in sheet.frames}
    subs: dict[tuple[str, int], str] = {}
    lines = []
    animations = []
    for tag in sheet.tags:
        fps = playback.length(tag.view) / playback.period  # frame steps a second
        entries = []
        for index, duration in zip(tag.period_frames(), tag.period_durations(), strict=True):
            if (tag.view, index) not in subs:
                subs[tag.view, index] = f"AtlasTexture_{len(subs)}"
                f = rects[tag.view, index]
                x, y, w, h = f.rect
                mw, mh = f.source_size[0] - w, f.source_size[1] - h
                lines += [
                    f'[sub_resource type="AtlasTexture" id="{subs[tag.view, index]}"]',
                    'atlas = ExtResource("1_sheet")',
                    f"region = Rect2({x}, {y}, {w}, {h})",
                    f"margin = Rect2({f.offset[0]}, {f.offset[1]}, {mw}, {mh})",
                    "",
                ]
            relative = duration * fps / 1000.0
            texture = f'SubResource("{subs[tag.view, index]}")'
            entries.append(f'{{\n"duration": {relative:.6g},\n"texture": {texture}\n}}')
        animations.append(
            "{\n"
            f'"frames": [{", ".join(entries)}],\n'
            '"loop": true,\n'
            f'"name": &{godot_string(tag.view)},\n'
            f'"speed": {fps:.6g}\n'
            "}"
        )
    header = [
        f'[gd_resource type="SpriteFrames" load_steps={len(subs) + 2} format=3]',
        "",
        f'[ext_resource type="Texture2D" path={godot_string(image)} id="1_sheet"]',
        "",
    ]
    body = ["[resource]", f"animations = [{', '.join(animations)}]", ""]
    return "\n".join(header + lines + body)

"""Frame files, animated previews, poses and the Godot resource of an export.

Each function returns the bytes or text of one output file (or, for the frames, a
mapping of relative paths to bytes); ``export.export_project`` writes them. Views reach
file names only through ``file_stems`` (safe characters, unique), and every other name
from the project goes through ``json`` or ``godot_string``.
"""

from __future__ import annotations

import io
import json
import re
from collections.abc import Mapping, Sequence

import numpy as np
from PIL import Image

from herdstudio import __version__
from herdstudio.core.animate.playback import Playback
from herdstudio.core.animate.sprites import Sprite, SpriteSet
from herdstudio.core.errors import ExportError, HerdstudioError
from herdstudio.core.export.link_json import poses_link
from herdstudio.core.export.sheet import Sheet
from herdstudio.core.pose.skeleton import load_template, template_to_json
from herdstudio.core.project.disk.atomic import encode_png
from herdstudio.core.project.model import Fit, Project

PREVIEW_GAP = 8
"""Pixels between views side by side in the previews."""
GIF_BACKGROUND = (255, 255, 255)
"""GIF has no partial transparency: its frames are composited on this colour."""
GIF_PALETTE_SAMPLE = 120_000
"""Pixels sampled (evenly, from all frames) to choose the GIF's shared palette."""


def file_stems(views: Sequence[str]) -> dict[str, str]:
    """A safe, unique file-name stem per view id (letters, digits, ``-`` and ``_``)."""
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
    """``frames/<stem>_<NN>.png`` per view, NN the cycle index (at least two digits); or
    ``frames/`` + ``pattern`` formatted with ``view`` (the stem), ``index`` (from 0) and
    ``frame`` (from 1), e.g. ``"{view}-{frame:03d}"`` (".png" is added)."""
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
    """The PNG bytes of every frame, keyed by relative path (``frame_paths``)."""
    paths = frame_paths(sprite_sets, stems, pattern)
    return {
        path: encode_png(sprite.rgba)
        for view, sprites in sprite_sets.items()
        for path, sprite in zip(paths[view], sprites.sprites, strict=True)
    }


# -- previews ----------------------------------------------------------------------------


def preview_frames(
    sprite_sets: Mapping[str, SpriteSet], playback: Playback
) -> tuple[list[np.ndarray], list[float]]:
    """One period of all views side by side: an RGBA image at each change, its ms."""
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
    """Durations rounded to multiples of ``unit`` ms, cumulatively (the total is kept)."""
    edges = np.concatenate([[0.0], np.cumsum(durations_ms)])
    rounded = [unit * round(e / unit) for e in edges]
    return [max(unit, b - a) for a, b in zip(rounded, rounded[1:], strict=False)]


def encode_gif(images: Sequence[np.ndarray], durations_ms: Sequence[float]) -> bytes:
    """An endlessly looping GIF (frames composited on ``GIF_BACKGROUND``, 10 ms units).

    All frames share one 255-colour palette (median cut over a sample of every frame), so
    colours do not flicker from frame to frame; frames are then dithered onto it.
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
    """An endlessly looping APNG with full alpha (each frame replaces the last)."""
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


# -- poses.json --------------------------------------------------------------------------


def poses_document(
    project: Project,
    sprite_sets: Mapping[str, SpriteSet],
    playback: Playback,
    sheet: Sheet,
    stems: Mapping[str, str],
    pattern: str | None = None,
) -> dict:
    """Per view and frame: each joint's quaternion (w, x, y, z), with template and axis
    (and the frame's file, named by ``pattern`` as in ``frame_paths``)."""
    paths = frame_paths(sprite_sets, stems, pattern)
    keys: dict[tuple[str, int], list[str]] = {}
    for f in sheet.frames:
        keys.setdefault((f.view, f.index), []).append(f.key)
    views = []
    for tag in sheet.tags:
        view = project.views[tag.view]
        sprites = sprite_sets[tag.view]
        frames = [
            _frame_json(
                project, sprite, index, paths[tag.view][index], keys.get((tag.view, index), [])
            )
            for index, sprite in enumerate(sprites.sprites)
        ]
        views.append(
            {
                "id": tag.view,
                "axis": view.axis if isinstance(view.axis, str) else list(view.axis),
                "template": view.template,
                "skeleton": _template_json(project, view.template),
                "kind": sprites.kind,
                "canvas": {"w": sprites.size[0], "h": sprites.size[1]},
                "anchor": {
                    "x": sprites.anchor_xy[0],
                    "y": sprites.anchor_xy[1],
                    "source": sprites.anchor_source,
                },
                "sprite_source": sprites.source,
                "sequence": list(playback.sequence(tag.view)),
                "step_ms": playback.frame_durations_ms(tag.view),
                "frames": frames,
            }
        )
    return {
        "format": "herdstudio-poses",
        "version": 1,
        "app": f"herdstudio {__version__}",
        "quaternion_order": "wxyz",
        "fps": playback.fps,
        "speed": playback.speed,
        "period_ms": round(playback.period * 1000.0, 3),
        "views": views,
        "link": poses_link(project),
    }


def _frame_json(project: Project, sprite: Sprite, index: int, file: str, keys: list[str]) -> dict:
    """One frame of poses.json: its snapshot, files, fit; or what an in-between blends."""
    fit = None if sprite.between else project.fits.get(sprite.snapshot_id)
    snapshot = project.snapshots.get(sprite.snapshot_id)
    frame = {
        "index": index,
        "snapshot": None if sprite.between else sprite.snapshot_id,
        "name": snapshot.name if snapshot is not None else "",
        "file": file,
        "sheet_frames": keys,
        "fit": None if fit is None else _fit_json(fit),
    }
    if sprite.between:
        a, b, t = sprite.between
        frame["between"] = {"from": a, "to": b, "t": round(t, 6)}
    return frame


def _fit_json(fit: Fit) -> dict:
    return {
        "template": fit.template,
        "joints": {name: [round(float(c), 8) for c in q] for name, q in fit.pose.items()},
        "placement": {k: float(v) for k, v in fit.placement.items()},
        "iou": float(fit.iou),
        "manual": bool(fit.manual),
    }


def _template_json(project: Project, template: str) -> dict | None:
    """The template's joints and rest offsets, so the file stands alone (None if unreadable)."""
    path = template
    if project.folder is not None and (template.endswith(".json") or "/" in template):
        path = str(project.folder / template)
    try:
        return template_to_json(load_template(path))
    except (HerdstudioError, OSError, ValueError):  # a missing template must not stop it
        return None


# -- Godot -------------------------------------------------------------------------------


def godot_string(text: str) -> str:
    """A Godot text-resource string literal (quotes, backslashes, control characters escaped)."""
    return json.dumps(text, ensure_ascii=False)


def godot_sprite_frames(sheet: Sheet, playback: Playback, *, image: str = "sprites.png") -> str:
    """A Godot 4 ``SpriteFrames`` resource: one animation per view over ``sprites.png``.

    Godot has no ping-pong animations, so a ping-pong tag is unrolled over one period.
    Each frame's relative ``duration`` is its hold (1 unless held) at the view's step rate.
    Trimmed frames keep their place in the canvas through ``AtlasTexture.margin``; the
    pivot is in ``poses.json`` (``AnimatedSprite2D.offset = (w/2 - x, h/2 - y)`` puts it
    at the node's origin).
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

"""``poses.json``: per view and frame, each joint's rotation, the template, axis and timing.

Frames name their files as ``frames.frame_paths`` does and list the sheet entries that
show them; an in-between frame names the two frames it blends instead of a fit.
"""

from __future__ import annotations

from collections.abc import Mapping

from herdstudio import __version__
from herdstudio.core.animate.playback import Playback
from herdstudio.core.animate.sprite_set import Sprite, SpriteSet
from herdstudio.core.errors import HerdstudioError
from herdstudio.core.export.frames import frame_paths
from herdstudio.core.export.link_json import poses_link
from herdstudio.core.export.sheet import Sheet
from herdstudio.core.pose.template_json import load_template, template_to_json
from herdstudio.core.project.model import Fit, Project


def poses_document(
    project: Project,
    sprite_sets: Mapping[str, SpriteSet],
    playback: Playback,
    sheet: Sheet,
    stems: Mapping[str, str],
    pattern: str | None = None,
) -> dict:
    """Per view and frame: each joint's quaternion (w, x, y, z), with template and axis.

    Parameters
    ----------
    project : Project
        Read only: views, snapshots, fits and link.
    sprite_sets : mapping of str to SpriteSet
        Each view's sprites in cycle order.
    playback : Playback
        Each view's sequence and step durations (``step_ms``, holds included).
    sheet : Sheet
        Which sheet entries show each frame.
    stems, pattern
        Name each frame's file, as in ``frame_paths``.

    Returns
    -------
    dict
        The ``herdstudio-poses`` version 1 document, JSON-able.
    """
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

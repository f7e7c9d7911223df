"""Synthetic herds for the sprite, playback and export tests: no other developer's code.

A "photo" holds several drawn animals (an ellipse body, a head and four legs swinging
through a gait cycle) at different places and sizes; each becomes a snapshot whose mask
is exactly what was drawn. ``synthetic_project`` returns a ``Project`` with one or two
views, their cycles, fits (root at the body centre) and, for two views, a link.
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

from herdstudio.core.project.model import Cycle, Fit, Link, Project, Snapshot, View


def draw_animal(phase: float, size: float) -> tuple[np.ndarray, tuple[float, float]]:
    """A bool mask of one animal at gait ``phase`` in [0, 1) and its body centre (x, y)."""
    w, h = int(3.2 * size), int(2.6 * size)
    canvas = np.zeros((h, w), np.uint8)
    cx, cy = 1.5 * size, 1.0 * size
    cv2.ellipse(canvas, (round(cx), round(cy)), (round(size), round(0.45 * size)), 0, 0, 360, 1, -1)
    head = (round(cx + 1.2 * size), round(cy - 0.5 * size))
    cv2.circle(canvas, head, round(0.3 * size), 1, -1)
    cv2.line(canvas, (round(cx + 0.7 * size), round(cy)), head, 1, max(2, round(0.2 * size)))
    swing = 0.5 * math.sin(2 * math.pi * phase)
    for k, hip in enumerate((-0.7, -0.5, 0.5, 0.7)):
        angle = swing if k % 2 == 0 else -swing
        top = (cx + hip * size, cy + 0.3 * size)
        foot = (top[0] + math.sin(angle) * 1.1 * size, top[1] + math.cos(angle) * 1.1 * size)
        cv2.line(
            canvas,
            tuple(round(v) for v in top),
            tuple(round(v) for v in foot),
            1,
            max(2, round(0.15 * size)),
        )
    return canvas.astype(bool), (cx, cy)


def _photo_and_snapshots(
    view: str,
    count: int,
    *,
    rng: np.random.Generator,
    flip_one: bool,
    sizes: tuple[float, float],
) -> tuple[np.ndarray, list[Snapshot], dict[str, Fit]]:
    sizes = [float(s) for s in rng.uniform(*sizes, count)]
    width = sum(int(3.2 * s) + 10 for s in sizes) + 10
    photo = np.zeros((int(3 * max(sizes)) + 20, width, 3), np.uint8)
    photo[:] = (170, 190, 120)
    snapshots, fits = [], {}
    x = 10
    for i, size in enumerate(sizes):
        phase = i / count
        mask, (cx, cy) = draw_animal(phase, size)
        flipped = flip_one and i == 1
        if flipped:
            mask = mask[:, ::-1]
            cx = mask.shape[1] - cx
        h, w = mask.shape
        y = 8 + int(rng.integers(0, 8))
        color = np.array([120 + 8 * i, 80 + 5 * i, 50], np.uint8)
        region = photo[y : y + h, x : x + w]
        region[mask] = color
        region[mask] = np.clip(
            region[mask].astype(int) + rng.integers(-12, 12, (mask.sum(), 3)), 0, 255
        )
        sid = f"{view}{i:02d}"
        snapshots.append(Snapshot(sid, view, mask, (x, y, w, h), flipped=flipped))
        fits[sid] = Fit(
            sid,
            "quadruped",
            {"root": (1.0, 0.0, 0.0, 0.0), "leg": _quat_z(0.5 * math.sin(2 * math.pi * phase))},
            {"tx": x + cx, "ty": y + cy, "scale": size, "flip": float(flipped)},
            0.9,
            "fit-inputs",
        )
        x += w + 10
    return photo, snapshots, fits


def _quat_z(angle: float) -> tuple[float, float, float, float]:
    return (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))


def synthetic_project(
    folder: Path,
    *,
    views: tuple[tuple[str, int, str], ...] = (("side", 6, "half"),),
    link: bool = True,
    seed: int = 0,
    write_photos: bool = True,
    sizes: tuple[float, float] = (14, 22),
) -> Project:
    """A project with ``views`` = ((view id, frame count, cycle kind), ...) and its photos.

    Photos go into ``folder`` (absolute paths in the views) unless ``write_photos`` is
    False, which leaves them missing (silhouette sprites). ``sizes`` bounds the animals'
    body length in pixels (about a third of their bbox width).
    """
    rng = np.random.default_rng(seed)
    project = Project()
    axes = ("side", "top", "front")
    for k, (view_id, count, kind) in enumerate(views):
        photo, snaps, fits = _photo_and_snapshots(
            view_id, count, rng=rng, flip_one=k == 0, sizes=sizes
        )
        path = folder / f"{k}.png"
        if write_photos:
            folder.mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(path), cv2.cvtColor(photo, cv2.COLOR_RGB2BGR))
        project.views[view_id] = View(view_id, str(path), axes[k % 3])
        for snap in snaps:
            project.snapshots[snap.id] = snap
        project.fits.update(fits)
        order = tuple(s.id for s in snaps)
        project.cycles[view_id] = Cycle(
            view_id,
            order,
            kind,
            1.0,
            {"Cs": 0.5, "Cu": 0.3, "Cd": 0.2},
            (),
            (order[0], order[-1]),
            "c",
        )
    if link and len(views) == 2:
        project.link = make_link(project, shift=1)
    return project


def full_length(count: int, kind: str) -> int:
    return 2 * count - 2 if kind == "half" and count >= 3 else count


def make_link(project: Project, *, shift: int, reversed_: bool = False) -> Link:
    """A link pairing the two views' made-full cycles resampled to the longer length."""
    a, b = list(project.cycles)[:2]
    la = full_length(len(project.cycles[a].order), project.cycles[a].kind)
    lb = full_length(len(project.cycles[b].order), project.cycles[b].kind)
    length = max(la, lb)
    sign = -1 if reversed_ else 1
    pairs = tuple((i, (sign * i + shift) % length) for i in range(length))
    return Link((a, b), shift, reversed_, tuple(0.0 for _ in range(length)), pairs, "l")

"""Sample projects for the project-format tests, and ways to compare them.

Used by the tests and by the child process of test_save_kill (imported by path).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path

import numpy as np
from PIL import Image

from herdstudio.core.project.disk.io import new_project
from herdstudio.core.project.model import (
    Cycle,
    Distances,
    Fit,
    Link,
    OrderingConstraints,
    Parameters,
    Project,
    Snapshot,
    mask_digest,
)


def write_photos(folder: Path) -> list[Path]:
    """Two small photos (a JPEG side view and a PNG top view) in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(7)
    side, top = folder / "side photo.jpg", folder / "top.png"
    Image.fromarray(rng.integers(0, 256, (120, 200, 3), dtype=np.uint8)).save(side)
    Image.fromarray(rng.integers(0, 256, (100, 120, 3), dtype=np.uint8)).save(top)
    return [side, top]


def blob(h: int, w: int, seed: int) -> np.ndarray:
    """A random filled ellipse mask of shape (h, w)."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w]
    cx, cy = rng.uniform(0.35, 0.65) * w, rng.uniform(0.35, 0.65) * h
    ax, ay = rng.uniform(0.25, 0.45) * w, rng.uniform(0.25, 0.45) * h
    return ((xx - cx) / ax) ** 2 + ((yy - cy) / ay) ** 2 <= 1


def sample_project(photos: list[Path], *, variant: int = 0, snapshots: int = 4) -> Project:
    """Two views, ``snapshots`` snapshots in the side view and two in the top view, and
    every kind of result. Different ``variant`` values give different masks and results."""
    project = new_project(photos, axes=["side", (0.0, 1.0, 0.25)], templates=["quadruped", "bird"])
    project.parameters = Parameters(points=80 + variant, lambda1=1.5, fps=24.0, seed=variant)
    side, top = list(project.views)
    for i in range(snapshots):
        sid = f"s{i + 1:02d}"
        bbox = (5 + 3 * i, 4 + 2 * i, 30 + i, 24 + (i % 3))
        mask = blob(bbox[3], bbox[2], seed=100 * variant + i)
        rect = (bbox[0] - 3, bbox[1] - 3, bbox[2] + 6, bbox[3] + 6) if i % 2 == 0 else None
        project.snapshots[sid] = Snapshot(
            sid, side, mask, bbox, flipped=i % 2 == 1, name=f"horse {i}", cut_rect=rect
        )
    for i in range(2):
        sid = f"t{i + 1:02d}"
        project.snapshots[sid] = Snapshot(
            sid,
            top,
            blob(20, 26, seed=50 + 100 * variant + i),
            (60, 10 + 30 * i, 26, 20),
            excluded=i == 1,
        )
    ids = tuple(s.id for s in project.snapshots_of(side))
    matrix = np.random.default_rng(variant).random((len(ids), len(ids)))
    project.distances[side] = Distances(ids, (matrix + matrix.T) / 2, inputs=f"d{variant}")
    project.cycles[side] = Cycle(
        side,
        ids[::-1],
        "half",
        3.25 + variant,
        {"Cs": 1.0, "Cu": 2.0, "Cd": 0.25},
        (ids[0],),
        (ids[-1], ids[1]),
        inputs=f"c{variant}",
    )
    project.cycles[top] = Cycle(
        top, ("t01", "t02"), "full", float("inf"), {"Cs": float("nan")}, (), ("t01", "t02"), "c"
    )
    project.fits["s01"] = Fit(
        "s01",
        "quadruped",
        {"root": (1.0, 0.0, 0.0, 0.0), "neck": (0.9, 0.1, 0.0, 0.42)},
        {"tx": 10.5, "ty": -2.0, "scale": 1.25, "flip": True},
        0.87,
        inputs=f"f{variant}",
        locked=("neck",),
        manual=True,
    )
    shift = (1 + variant) % 4  # a valid link of 4 frames (load checks shift and pairs)
    pairs = tuple((i, (shift - i) % 4) for i in range(4))
    project.link = Link((side, top), shift, True, (0.5, 0.25, 1.0, 0.75), pairs, "l")
    project.constraints[side] = OrderingConstraints(extremes=(ids[0], ids[2]), pinned=ids[:2])
    return project


def project_state(project: Project) -> dict:
    """Everything a project holds, as plain comparable data (files by content hash)."""

    def image_hash(view_id: str) -> str:
        return hashlib.sha1(project.image_path(view_id).read_bytes()).hexdigest()

    return {
        "views": [
            (v.id, image_hash(v.id), v.axis, Path(v.template).name) for v in project.views.values()
        ],
        "snapshots": [
            (s.id, s.view, s.bbox, s.flipped, s.excluded, s.name, s.cut_rect, mask_digest(s.mask))
            for s in project.snapshots.values()
        ],
        "parameters": asdict(project.parameters),
        "constraints": {k: (c.extremes, c.pinned) for k, c in project.constraints.items()},
        "distances": {
            k: (d.snapshot_ids, d.matrix.tobytes(), d.inputs) for k, d in project.distances.items()
        },
        "cycles": {k: _plain(c) for k, c in project.cycles.items()},
        "fits": {k: _plain(f) for k, f in project.fits.items()},
        "link": _plain(project.link) if project.link else None,
    }


def _plain(value: object) -> str:
    """A dataclass value as text (mappings sorted; NaN equals itself as text)."""

    def norm(v: object) -> object:
        return sorted(v.items()) if isinstance(v, Mapping) else v

    return repr({name: norm(getattr(value, name)) for name in value.__slots__})


def tree_digest(folder: Path) -> dict[str, str]:
    """Every file and link under ``folder`` with its content hash (links by target)."""
    digest = {}
    for root, dirs, files in os.walk(folder):
        for name in sorted(dirs + files):
            path = Path(root) / name
            key = path.relative_to(folder).as_posix()
            if path.is_symlink():
                digest[key] = "link:" + os.readlink(path)
            elif path.is_file():
                digest[key] = hashlib.sha1(path.read_bytes()).hexdigest()
            else:
                digest[key] = "dir"
    return digest

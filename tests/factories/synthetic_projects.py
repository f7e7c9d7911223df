"""Small synthetic projects for the panel tests: a photo of ellipse 'animals' on disk.

Each snapshot is an ellipse whose axes go round a loop (a breathing motion), so the
snapshots have a true cycle order and the ordering step has something to find.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from PIL import Image

from herdstudio.core.project.model import Cycle, Project, Snapshot, View

CELL = 80


def ellipse_mask(a: float, b: float, size: int = CELL) -> np.ndarray:
    """A centred filled ellipse with semi-axes ``a`` (x) and ``b`` (y)."""
    yy, xx = np.mgrid[0:size, 0:size] - (size - 1) / 2
    return (xx / a) ** 2 + (yy / b) ** 2 <= 1.0


def breathing_axes(n: int) -> list[tuple[float, float]]:
    """Semi-axes of ``n`` ellipses round one loop of shapes."""
    return [
        (22 + 12 * math.cos(2 * math.pi * k / n), 14 + 8 * math.sin(2 * math.pi * k / n))
        for k in range(n)
    ]


def ellipse_project(folder: Path, n: int = 8, *, view: str = "side", seed: int = 3) -> Project:
    """A one-view project: ``n`` ellipse snapshots (shuffled) cut from a photo in ``folder``."""
    rng = np.random.default_rng(seed)
    axes = breathing_axes(n)
    photo = np.full((CELL, CELL * n, 3), 235, np.uint8)
    project = Project(folder=folder)
    (folder / "images").mkdir(parents=True, exist_ok=True)
    for slot, k in enumerate(rng.permutation(n)):
        mask = ellipse_mask(*axes[k])
        x0 = slot * CELL
        photo[:, x0 : x0 + CELL][mask] = (150 + 10 * (k % 3), 90, 60)
        snapshot_id = f"s{slot + 1:02d}"
        project.snapshots[snapshot_id] = Snapshot(
            id=snapshot_id, view=view, mask=mask, bbox=(x0, 0, CELL, CELL), name=f"phase {k}"
        )
    Image.fromarray(photo).save(folder / "images" / f"{view}.png")
    project.views[view] = View(id=view, image=f"images/{view}.png", axis="side")
    return project


def true_phase(project: Project, snapshot_id: str) -> int:
    """The loop position an ellipse snapshot was drawn at."""
    return int(project.snapshots[snapshot_id].name.split()[-1])


def ordered_cycle(project: Project, view: str, kind: str = "full") -> Cycle:
    """The true cycle of a view's ellipse snapshots (by drawn phase), as a ``Cycle``."""
    order = tuple(
        sorted((s.id for s in project.snapshots_of(view)), key=lambda s: true_phase(project, s))
    )
    terms = {"Cs": 0.1, "Cu": 0.01, "Cd": 0.5}
    return Cycle(view, order, kind, 0.4, terms, (), (order[0], order[len(order) // 2]), "given")


def two_view_project(folder: Path, n_side: int = 6, n_top: int = 4) -> Project:
    """Side and top views of ellipse snapshots, each with its true cycle."""
    project = ellipse_project(folder, n_side, view="side")
    top = ellipse_project(folder / "top-part", n_top, view="top", seed=5)
    (folder / "images" / "top.png").write_bytes((folder / "top-part/images/top.png").read_bytes())
    project.views["top"] = View(id="top", image="images/top.png", axis="top")
    for snapshot in top.snapshots.values():
        sid = f"t{snapshot.id[1:]}"
        project.snapshots[sid] = Snapshot(
            id=sid, view="top", mask=snapshot.mask, bbox=snapshot.bbox, name=snapshot.name
        )
    project.cycles["side"] = ordered_cycle(project, "side")
    project.cycles["top"] = ordered_cycle(project, "top")
    return project


def horse_project(folder: Path, n: int = 2, seed: int = 7) -> Project:
    """Side-view snapshots of the horse template drawn in a few random poses."""
    from herdstudio.core.pose.fitting import angles_pose
    from herdstudio.core.pose.kinematics import Placement
    from herdstudio.core.pose.render import render_skeleton
    from herdstudio.core.pose.template_json import load_template

    rng = np.random.default_rng(seed)
    template = load_template("horse")
    size = 160
    photo = np.full((size, size * n, 3), 225, np.uint8)
    project = Project(folder=folder)
    (folder / "images").mkdir(parents=True, exist_ok=True)
    legs = ("stifle_r", "stifle_l", "elbow_r", "elbow_l", "hock_r", "knee_r")
    for k in range(n):
        angles = {joint: float(rng.uniform(-25, 25)) for joint in legs}
        pose = angles_pose(template, angles, "side")
        mask = render_skeleton(template, pose, "side", Placement(70, 80, 28.0), (size, size))
        photo[:, k * size : (k + 1) * size][mask] = (120, 80, 50)
        sid = f"h{k + 1:02d}"
        project.snapshots[sid] = Snapshot(sid, "side", mask, (k * size, 0, size, size))
    Image.fromarray(photo).save(folder / "images" / "side.png")
    project.views["side"] = View(id="side", image="images/side.png", axis="side", template="horse")
    return project

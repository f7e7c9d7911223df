"""Synthetic silhouettes that do not belong to a side-on walking cycle: a front view and
an animal lying down, among side-view walkers (``export_synth.draw_animal``)."""

from __future__ import annotations

import cv2
import numpy as np
from factories.export_synth import draw_animal

from herdstudio.core.project.model import Parameters, Project, Snapshot, View


def front_view(size: float) -> np.ndarray:
    """An animal facing the camera: a narrow body, the head on top, two parallel legs."""
    w, h = int(1.4 * size), int(2.6 * size)
    canvas = np.zeros((h, w), np.uint8)
    cx = w // 2
    cv2.ellipse(
        canvas, (cx, round(1.1 * size)), (round(0.5 * size), round(0.55 * size)), 0, 0, 360, 1, -1
    )
    cv2.circle(canvas, (cx, round(0.45 * size)), round(0.35 * size), 1, -1)
    for dx in (-0.25, 0.25):
        x = round(cx + dx * size)
        cv2.line(canvas, (x, round(1.4 * size)), (x, h - 2), 1, max(2, round(0.15 * size)))
    return canvas.astype(bool)


def lying(size: float) -> np.ndarray:
    """An animal lying down: a flat body on the ground, the head up at one end, no legs."""
    w, h = int(3.0 * size), int(1.1 * size)
    canvas = np.zeros((h, w), np.uint8)
    cv2.ellipse(
        canvas,
        (round(1.4 * size), round(0.75 * size)),
        (round(1.3 * size), round(0.33 * size)),
        0,
        0,
        360,
        1,
        -1,
    )
    cv2.circle(canvas, (round(2.6 * size), round(0.4 * size)), round(0.3 * size), 1, -1)
    return canvas.astype(bool)


def herd_project(extra: dict[str, np.ndarray]) -> Project:
    """Six side-view walkers at several gait phases, plus the ``extra`` masks."""
    project = Project(parameters=Parameters(auto_heading=False))
    project.views["v"] = View("v", "/nonexistent.png")
    masks = {
        f"s{i}": draw_animal(i / 6, size)[0] for i, size in enumerate((20, 22, 24, 21, 23, 22))
    }
    x = 10
    for sid, mask in {**masks, **extra}.items():
        project.snapshots[sid] = Snapshot(sid, "v", mask, (x, 10, mask.shape[1], mask.shape[0]))
        x += mask.shape[1] + 10
    return project

"""Small synthetic photos for the cut tools: a disc with a clear edge, a body with a thin leg."""

from __future__ import annotations

import cv2
import numpy as np


def disc_photo(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A dark disc (radius 40) on a light, noisy ground: a clear edge to follow."""
    rng = np.random.default_rng(seed)
    truth = np.zeros((140, 160), np.uint8)
    cv2.circle(truth, (80, 70), 40, 1, -1)
    image = np.where(truth[..., None] > 0, 60.0, 190.0) + rng.normal(0, 4, (140, 160, 3))
    return np.clip(image, 0, 255).astype(np.uint8), truth.astype(bool)


def leg_photo(seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """A brown body with a thin leg (7 px wide, 60 px long) on a green, noisy ground."""
    rng = np.random.default_rng(seed)
    labels = np.zeros((140, 120), np.uint8)
    cv2.ellipse(labels, (60, 35), (40, 20), 0, 0, 360, 1, -1)
    labels[50:115, 57:64] = 2  # the leg
    colors = np.array([(70, 140, 60), (140, 90, 50), (140, 90, 50)], np.float64)
    image = colors[labels] + rng.normal(0, 5, (140, 120, 3))
    return np.clip(image, 0, 255).astype(np.uint8), labels == 2

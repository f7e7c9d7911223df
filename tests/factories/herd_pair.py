"""Two touching animals of one colour: the joint cut's and the lock's test photo."""

from __future__ import annotations

import cv2
import numpy as np

LEFT_RECT = (26, 36, 205, 90)  # loose: it holds most of the calf beside the cow
CALF_RECT = (130, 56, 90, 68)


def two_touching(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A cow and a calf of one colour, touching (a darker rim where they meet), on grass."""
    rng = np.random.default_rng(seed)
    labels = np.zeros((160, 260), np.uint8)
    cv2.ellipse(labels, (90, 80), (60, 40), 0, 0, 360, 1, -1)
    cv2.ellipse(labels, (175, 90), (40, 30), 0, 0, 360, 2, -1)
    image = np.zeros((160, 260, 3)) + np.array([70, 140, 60])
    image[labels > 0] = (150, 100, 60)
    rim = cv2.morphologyEx((labels == 2).astype(np.uint8), cv2.MORPH_GRADIENT, np.ones((3, 3)))
    image[(rim > 0) & (labels > 0)] = (110, 70, 40)
    image += rng.normal(0, 6, image.shape)
    return np.clip(image, 0, 255).astype(np.uint8), labels

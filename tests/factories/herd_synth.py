"""A synthetic herd: textured animals of one colour, touching, on a textured background.

The animals (body, neck, head, four legs) stand in front of bushes of their own tone
that reach down to their backs (``horizon``), as the elephants of COCO photo 597 do: a
single cut cannot tell animal from bush there, the herd's shapes can. ``size`` scales the
whole scene; ``bush`` may be given another tone (then the background is distinct).
"""

from __future__ import annotations

import cv2
import numpy as np

FUR = (85, 80, 78)
GRASS = (150, 130, 80)
LEFT_RECT = (26, 36, 205, 90)
"""A loose box around the cow of ``two_touching``: it holds most of the calf beside it."""
CALF_RECT = (130, 56, 90, 68)
"""A box around the calf of ``two_touching``."""


def animal(canvas: np.ndarray, x: float, y: float, scale: float, value: int) -> None:
    """Draw one quadruped centred on (x, y) with label ``value``."""

    def p(dx: float, dy: float) -> tuple[int, int]:
        return round(x + dx * scale), round(y + dy * scale)

    def r(v: float) -> int:
        return max(1, round(v * scale))

    cv2.ellipse(canvas, p(0, 0), (r(34), r(16)), 0, 0, 360, value, -1)
    cv2.line(canvas, p(26, -6), p(40, -22), value, r(9))
    cv2.circle(canvas, p(44, -26), r(9), value, -1)
    for dx in (-26, -16, 16, 26):
        cv2.line(canvas, p(dx, 8), p(dx + 2, 40), value, r(6))


def herd_photo(
    rng: np.random.Generator,
    count: int = 5,
    size: float = 1.0,
    horizon: float = 85.0,
    bush: tuple[int, int, int] = FUR,
):
    """(image uint8 RGB, [(rect x, y, w, h, truth bool mask)]), animals left to right.

    Rectangles are the animals' tight boxes grown by 4 px, as the benchmark's.
    """
    height, width = round(160 * size), round((80 + 80 * count) * size)
    labels = np.zeros((height, width), np.uint8)
    for i in range(count):
        scale = (1.0 + 0.08 * (i % 3)) * size
        animal(labels, (60 + 80 * i) * size, (80 + (i % 2) * 6) * size, scale, i + 1)
    yy = np.arange(height)[:, None] * np.ones((1, width))
    noise = rng.normal(0, 1, (height, width))
    blobs = cv2.GaussianBlur(rng.normal(0, 1, (height, width)), (0, 0), 6 * size)
    blobs /= blobs.std()
    top = (yy < (horizon + 10 * np.sin(np.arange(width) / (17.0 * size))[None, :]) * size)[
        ..., None
    ]
    image = np.where(top, np.array(bush), np.array(GRASS)) + 25 * 0.25 * blobs[..., None]
    image = image + 10 * noise[..., None]
    fur = np.array(FUR) + 14 * rng.normal(0, 1, (height, width, 1))
    image = np.where((blobs > 0.8)[..., None] & top, fur - 5, image)
    image = np.where((labels > 0)[..., None], fur, image)
    image = np.clip(image, 0, 255).astype(np.uint8)
    animals = []
    for i in range(count):
        truth = labels == i + 1
        ys, xs = np.nonzero(truth)
        x0, y0 = max(0, xs.min() - 4), max(0, ys.min() - 4)
        x1, y1 = min(width, xs.max() + 5), min(height, ys.max() + 5)
        animals.append(((int(x0), int(y0), int(x1 - x0), int(y1 - y0)), truth))
    return image, animals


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


def in_photo(piece, shape: tuple[int, int]) -> np.ndarray:
    """A cut-out's mask (``mask`` over its ``bbox``, as a snapshot, member or draft holds
    it) in the photo's frame of ``shape``; all False for None."""
    out = np.zeros(shape, bool)
    if piece is not None:
        x, y, w, h = piece.bbox
        out[y : y + h, x : x + w] = piece.mask
    return out

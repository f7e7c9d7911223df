"""Checking a proposed box: does it look like the example, and where does the animal end?

``edge_similarity`` compares the gradient orientations (HOG, ``HOG_SIDE`` pixels) of a box
with those of the accepted animal's box, either way round: colour-blind evidence that
the box holds the same kind of outline (legs, back, wings), not a bush or a post.
``refine_box`` runs a small GrabCut (``CHECK_SIDE`` pixels) around a candidate box of
``proposals.propose_boxes``, started from the matched silhouette (its inner core sure
foreground, the rest of the box and a surround ring of ``GROW`` probable), and returns
the box of the cut's largest piece. Template matching lands a scale step or a few pixels
off; the cut snaps the box to the animal's outline, which is what a box's IoU needs.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

GROW = 0.3
"""The cut looks this share of the box's width/height past each side of it."""
CHECK_SIDE = 64
"""Longer side (pixels) of the crop the cheap cut runs on."""
CORE = 0.6
"""Silhouette pixels at least this share of its deepest inner distance start sure foreground."""
ITERATIONS = 2
HOG_SIDE = 48
"""Longer side (pixels) of the window both boxes are reduced to for ``edge_similarity``."""
HOG_MARGIN = 0.1
"""Share of a box's width/height added on each side before its HOG is taken."""

FloatBox = tuple[float, float, float, float]


def _crop(
    small: np.ndarray, box: Sequence[float]
) -> tuple[np.ndarray, tuple[int, int], tuple[float, float], tuple[int, int, int, int]] | None:
    """The box grown by ``GROW``, cropped and reduced to ``CHECK_SIDE``: crop, its origin,
    its scale (x, y), and the box inside it (x0, y0, x1, y1); None if too small."""
    x, y, w, h = box
    height, width = small.shape[:2]
    x0, y0 = max(0, int(x - GROW * w)), max(0, int(y - GROW * h))
    x1 = min(width, int(np.ceil(x + w + GROW * w)))
    y1 = min(height, int(np.ceil(y + h + GROW * h)))
    if x1 - x0 < 8 or y1 - y0 < 8:
        return None
    r = CHECK_SIDE / max(x1 - x0, y1 - y0)
    cw, ch = max(8, round((x1 - x0) * r)), max(8, round((y1 - y0) * r))
    crop = cv2.resize(small[y0:y1, x0:x1], (cw, ch), interpolation=cv2.INTER_AREA)
    sx, sy = cw / (x1 - x0), ch / (y1 - y0)
    inner = (
        max(0, round((x - x0) * sx)),
        max(0, round((y - y0) * sy)),
        min(cw, round((x + w - x0) * sx)),
        min(ch, round((y + h - y0) * sy)),
    )
    if inner[2] - inner[0] < 2 or inner[3] - inner[1] < 2:
        return None
    return crop, (x0, y0), (sx, sy), inner


def refine_box(small: np.ndarray, box: Sequence[float], silhouette: np.ndarray) -> FloatBox | None:
    """The box of the animal a cheap cut finds around ``box``, started from ``silhouette``.

    Parameters
    ----------
    small : (H, W, 3) uint8 ndarray
        The reduced photo, RGB.
    box : (x, y, w, h) sequence of float
        The candidate, in ``small``'s pixels.
    silhouette : (h, w) float ndarray
        The matched silhouette in [0, 1], stretched over ``box``.

    Returns
    -------
    (x, y, w, h) tuple of float or None
        The box of the cut's largest piece, in ``small``'s pixels; None when the box is too
        small, the silhouette misses it, or the cut fails or finds nothing.

    Notes
    -----
    Seeds OpenCV's RNG with 0 (the cut is deterministic).
    """
    cropped = _crop(small, box)
    if cropped is None:
        return None
    crop, (x0, y0), (sx, sy), (bx0, by0, bx1, by1) = cropped
    inside = cv2.resize(silhouette, (bx1 - bx0, by1 - by0), interpolation=cv2.INTER_AREA) > 0.5
    if not inside.any():
        return None
    labels = np.full(crop.shape[:2], cv2.GC_PR_BGD, np.uint8)
    region = labels[by0:by1, bx0:bx1]
    region[inside] = cv2.GC_PR_FGD
    depth = cv2.distanceTransform(inside.astype(np.uint8), cv2.DIST_L2, 3)
    region[depth >= CORE * depth.max()] = cv2.GC_FGD
    labels[[0, -1], :] = cv2.GC_BGD
    labels[:, [0, -1]] = cv2.GC_BGD
    cv2.setRNGSeed(0)
    models = np.zeros((1, 65)), np.zeros((1, 65))
    try:
        cv2.grabCut(crop, labels, None, *models, ITERATIONS, cv2.GC_INIT_WITH_MASK)
    except cv2.error:  # a colour model with too few pixels: keep the matched box
        return None
    count, _, stats, _ = cv2.connectedComponentsWithStats(
        (labels & 1).astype(np.uint8), connectivity=8
    )
    if count < 2:
        return None
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    px, py, pw, ph = (float(v) for v in stats[largest, :4])
    return (x0 + px / sx, y0 + py / sy, pw / sx, ph / sy)


def hog_window(box: Sequence[float]) -> tuple[int, int]:
    """The (w, h) HOG window for boxes like ``box``: its aspect, ``HOG_SIDE`` long, in cells.

    Parameters
    ----------
    box : (x, y, w, h) sequence of float

    Returns
    -------
    (w, h) tuple of int
        Multiples of 8, each at least 16.
    """
    r = HOG_SIDE / max(1.0, box[2], box[3])
    return max(16, round(box[2] * r / 8) * 8), max(16, round(box[3] * r / 8) * 8)


def edge_descriptors(
    gray: np.ndarray, box: Sequence[float], window: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray] | None:
    """Unit centred HOG vectors of ``box`` (grown by ``HOG_MARGIN``), as seen and mirrored.

    Parameters
    ----------
    gray : (H, W) uint8 ndarray
        The reduced photo's luminance.
    box : (x, y, w, h) sequence of float
        In ``gray``'s pixels.
    window : (w, h) tuple of int
        The box is reduced to this (``hog_window``).

    Returns
    -------
    (seen, mirrored) tuple of 1-D float32 ndarray or None
        None when less than 2 pixels of the box each way lie on the photo.
    """
    x, y, w, h = box
    height, width = gray.shape
    x0, y0 = int(max(0, x - HOG_MARGIN * w)), int(max(0, y - HOG_MARGIN * h))
    x1 = int(min(width, x + w + HOG_MARGIN * w))
    y1 = int(min(height, y + h + HOG_MARGIN * h))
    if x1 - x0 < 2 or y1 - y0 < 2:
        return None
    crop = cv2.resize(gray[y0:y1, x0:x1], window, interpolation=cv2.INTER_AREA)
    hog = cv2.HOGDescriptor(window, (16, 16), (8, 8), (8, 8), 9)
    out = []
    for view in (crop, np.ascontiguousarray(crop[:, ::-1])):
        vector = hog.compute(view).ravel()
        vector -= vector.mean()  # centred: any texture alike scores 0, not ~0.8
        out.append(vector / (float(np.linalg.norm(vector)) + 1e-6))
    return out[0], out[1]


def edge_similarity(
    gray: np.ndarray,
    box: Sequence[float],
    window: tuple[int, int],
    reference: tuple[np.ndarray, np.ndarray],
) -> float:
    """Cosine similarity of ``box``'s HOG with the reference's, the better facing.

    Parameters
    ----------
    gray, box, window
        As for ``edge_descriptors``.
    reference : (seen, mirrored) tuple of 1-D float32 ndarray
        ``edge_descriptors`` of the example, with the same ``window``.

    Returns
    -------
    float
        In [0, 1]; 0 for a box off the photo.
    """
    found = edge_descriptors(gray, box, window)
    if found is None:
        return 0.0
    return max(0.0, float(found[0] @ reference[0]), float(found[0] @ reference[1]))

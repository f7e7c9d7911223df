"""Tidying a cut-out mask: stray pieces, small holes, and the tight box around it.

GrabCut leaves specks of background that match the animal's colours and pinholes where a
highlight matched the background. ``clean_mask`` drops pieces much smaller than the
largest one and fills holes much smaller than the animal, but never drops a piece the
user marked as sure foreground nor fills a hole marked as sure background. Pieces are
8-connected, holes 4-connected (the usual pairing, so a diagonal gap is not a hole).
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

BBox = tuple[int, int, int, int]


def _components(mask: np.ndarray, connectivity: int) -> tuple[np.ndarray, np.ndarray]:
    """Label image and per-label areas (label 0 = not in ``mask``)."""
    count, labels, stats, _ = cv2.connectedComponentsWithStats(
        mask.astype(np.uint8), connectivity=connectivity, ltype=cv2.CV_32S
    )
    areas = stats[:, cv2.CC_STAT_AREA].copy()
    areas[0] = 0
    return labels, areas[:count]


def _touched(labels: np.ndarray, marks: np.ndarray | None, count: int) -> np.ndarray:
    """Which labels have at least one pixel in ``marks``."""
    hit = np.zeros(count, bool)
    if marks is not None and marks.any():
        hit[np.unique(labels[marks])] = True
    hit[0] = False
    return hit


def drop_small_pieces(
    mask: np.ndarray,
    *,
    keep_fraction: float = 0.1,
    min_area: int = 0,
    keep: np.ndarray | None = None,
) -> np.ndarray:
    """Keep the largest piece and every piece of at least ``keep_fraction`` of its area.

    Pieces under ``min_area`` pixels go too (except the largest); pieces touching ``keep``
    (a bool mask, e.g. sure-foreground strokes) always stay.

    Parameters
    ----------
    mask : (H, W) bool ndarray
        The cut-out; pieces are 8-connected.
    keep_fraction, min_area
        As for ``clean_mask``.
    keep : (H, W) bool ndarray, optional
        Pieces with a pixel here are never dropped.

    Returns
    -------
    (H, W) bool ndarray
        A new mask (a copy of ``mask`` when it has at most one piece).
    """
    labels, areas = _components(mask, 8)
    if len(areas) <= 2:
        return np.asarray(mask, bool).copy()
    largest = areas.max()
    wanted = (areas >= max(keep_fraction * largest, min_area)) | (areas == largest)
    wanted |= _touched(labels, keep, len(areas))
    wanted[0] = False
    return wanted[labels]


def fill_small_holes(
    mask: np.ndarray,
    *,
    max_hole_fraction: float = 0.01,
    protect: np.ndarray | None = None,
) -> np.ndarray:
    """Fill holes of at most ``max_hole_fraction`` of the mask's area.

    A hole is a background region not touching the array's border; holes touching
    ``protect`` (e.g. sure-background strokes) stay open.

    Parameters
    ----------
    mask : (H, W) bool ndarray
        The cut-out; holes are 4-connected.
    max_hole_fraction
        As for ``clean_mask``.
    protect : (H, W) bool ndarray, optional
        Holes with a pixel here are never filled.

    Returns
    -------
    (H, W) bool ndarray
        A new mask.
    """
    mask = np.asarray(mask, bool)
    labels, areas = _components(~mask, 4)
    count = len(areas)
    if count <= 1:
        return mask.copy()
    border = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    fill = areas <= max_hole_fraction * mask.sum()
    fill[border] = False
    fill &= ~_touched(labels, protect, count)
    fill[0] = False
    return mask | fill[labels]


def clean_mask(
    mask: np.ndarray,
    *,
    keep_fraction: float = 0.1,
    min_area: int = 0,
    max_hole_fraction: float = 0.01,
    sure_fg: np.ndarray | None = None,
    sure_bg: np.ndarray | None = None,
) -> np.ndarray:
    """``drop_small_pieces`` then ``fill_small_holes``, respecting sure strokes.

    The defaults are what ``segmentation.grabcut`` uses (chosen on held-out horse photos,
    see benchmarks/results/grabcut.md): a thin stem that GrabCut broke still leaves both
    halves (pieces of 10% of the largest stay), pinholes under 1% of the area close.

    Parameters
    ----------
    mask : (H, W) bool ndarray
        The cut-out, True = the animal.
    keep_fraction : float
        Keep every piece of at least this fraction of the largest piece's area.
    min_area : int
        Also drop pieces smaller than this many pixels.
    max_hole_fraction : float
        Fill holes of at most this fraction of the mask's area.
    sure_fg, sure_bg : (H, W) bool ndarray, optional
        Pixels the user painted as sure foreground / background; never changed.

    Returns
    -------
    (H, W) bool ndarray
        A new mask; ``mask`` is not modified.

    Examples
    --------
    >>> mask = np.zeros((24, 30), bool)
    >>> mask[2:22, 2:22] = True  # the animal, 400 pixels
    >>> mask[10, 10] = False  # a pinhole
    >>> mask[5, 27] = True  # a speck of background
    >>> cleaned = clean_mask(mask)
    >>> bool(cleaned[10, 10]), bool(cleaned[5, 27]), int(cleaned.sum())
    (True, False, 400)
    """
    kept = drop_small_pieces(mask, keep_fraction=keep_fraction, min_area=min_area, keep=sure_fg)
    return fill_small_holes(kept, max_hole_fraction=max_hole_fraction, protect=sure_bg)


def mask_to_bbox(mask: np.ndarray, *, offset: Sequence[int] = (0, 0)) -> BBox | None:
    """The tight (x, y, w, h) box of a mask's True pixels (shifted by ``offset``), or None.

    Parameters
    ----------
    mask : (H, W) bool ndarray
    offset : (x, y) sequence of int
        Added to the box's corner, e.g. where a crop sits in the photo.

    Returns
    -------
    (x, y, w, h) tuple of int or None
        None for an empty mask.

    Examples
    --------
    >>> mask = np.zeros((5, 6), bool)
    >>> mask[1:3, 2:5] = True
    >>> mask_to_bbox(mask), mask_to_bbox(mask, offset=(10, 20))
    ((2, 1, 3, 2), (12, 21, 3, 2))
    """
    mask = np.asarray(mask, bool)
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    x0, y0 = int(cols[0]), int(rows[0])
    return (
        x0 + int(offset[0]),
        y0 + int(offset[1]),
        int(cols[-1]) - x0 + 1,
        int(rows[-1]) - y0 + 1,
    )


def crop_to_mask(mask: np.ndarray, *, offset: Sequence[int] = (0, 0)) -> tuple[np.ndarray, BBox]:
    """The mask cut to its tight box, and that box in photo coordinates.

    Parameters
    ----------
    mask, offset
        As for ``mask_to_bbox``.

    Returns
    -------
    crop : (h, w) bool ndarray
        A copy; (0, 0) for an empty mask.
    box : (x, y, w, h) tuple of int
        ``mask_to_bbox``'s box; (offset x, offset y, 0, 0) for an empty mask.
    """
    mask = np.asarray(mask, bool)
    bbox = mask_to_bbox(mask, offset=offset)
    if bbox is None:
        return np.zeros((0, 0), bool), (int(offset[0]), int(offset[1]), 0, 0)
    x, y, w, h = bbox
    dx, dy = x - int(offset[0]), y - int(offset[1])
    return mask[dy : dy + h, dx : dx + w].copy(), bbox

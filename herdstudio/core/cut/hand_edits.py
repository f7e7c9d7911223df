"""Hand edits of a cut-out mask (brush, eraser, polygon), Qt-free.

The cut panel's brush, eraser and lasso change a draft's mask directly; ``apply_edit``
does it on plain arrays so the GUI and any script edit a mask the same way. The mask
covers a box of the photo; the box grows to hold what is painted, clipped to the photo.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from herdstudio.core.cut.strokes import Stroke, paint_strokes, polygon_mask

BBox = tuple[int, int, int, int]


def clip_box(x0: float, y0: float, x1: float, y1: float, width: int, height: int) -> BBox:
    """The box (x0, y0)-(x1, y1) rounded outwards and clipped to a width x height photo.

    Parameters
    ----------
    x0, y0, x1, y1 : float
        Photo pixels.
    width, height : int
        The photo's size.

    Returns
    -------
    (x, y, w, h) tuple of int
        ``w`` or ``h`` is 0 for a box entirely outside the photo.
    """
    ix0, iy0 = max(0, math.floor(x0)), max(0, math.floor(y0))
    ix1, iy1 = min(width, math.ceil(x1)), min(height, math.ceil(y1))
    return ix0, iy0, max(0, ix1 - ix0), max(0, iy1 - iy0)


def union_box(a: BBox | None, b: BBox) -> BBox:
    """The smallest (x, y, w, h) box holding both (an empty or missing one is ignored).

    Parameters
    ----------
    a : (x, y, w, h) tuple of int or None
    b : (x, y, w, h) tuple of int
        An empty one (an edit entirely off the photo, clipped away) leaves ``a`` as it is.

    Returns
    -------
    (x, y, w, h) tuple of int
    """
    if a is None or a[2] == 0 or a[3] == 0:
        return b
    if b[2] == 0 or b[3] == 0:
        return a
    x0, y0 = min(a[0], b[0]), min(a[1], b[1])
    x1, y1 = max(a[0] + a[2], b[0] + b[2]), max(a[1] + a[3], b[1] + b[3])
    return x0, y0, x1 - x0, y1 - y0


def reframe(mask: np.ndarray | None, bbox: BBox | None, frame: BBox) -> np.ndarray:
    """``mask`` (covering ``bbox``) placed on a False canvas covering ``frame``.

    Parameters
    ----------
    mask : (h, w) bool ndarray or None
    bbox : (x, y, w, h) tuple of int or None
        Where ``mask`` sits in the photo; must lie inside ``frame``.
    frame : (x, y, w, h) tuple of int

    Returns
    -------
    (frame h, frame w) bool ndarray
        All False when ``mask`` or ``bbox`` is None or ``mask`` is empty.
    """
    out = np.zeros((frame[3], frame[2]), bool)
    if mask is not None and bbox is not None and mask.size:
        dx, dy = bbox[0] - frame[0], bbox[1] - frame[1]
        out[dy : dy + mask.shape[0], dx : dx + mask.shape[1]] = mask
    return out


def apply_edit(
    mask: np.ndarray | None, bbox: BBox | None, edit: tuple[str, Any], size: tuple[int, int]
) -> tuple[np.ndarray, BBox]:
    """Apply one hand edit to ``mask`` covering ``bbox``; the new mask and its box.

    Parameters
    ----------
    mask : (h, w) bool ndarray or None
        None for no mask yet.
    bbox : (x, y, w, h) tuple of int or None
        Where ``mask`` sits in the photo.
    edit : ("stroke", Stroke) or ("polygon", ((N, 2) float ndarray, bool))
        A stroke (added or removed by its label) or a lasso's photo points and whether
        it subtracts.
    size : (W, H) tuple of int
        The photo's size; the box grows to hold the edit, clipped to the photo.

    Returns
    -------
    mask : (h', w') bool ndarray
    box : (x, y, w, h) tuple of int
        The union of ``bbox`` and the edit's clipped extent (never shrinks); an edit
        entirely off the photo leaves it as it was.
    """
    kind, payload = edit
    width, height = size
    if kind == "stroke":
        x0, y0, x1, y1 = payload.extent()
    else:
        pts = payload[0]
        x0, y0 = pts[:, 0].min(), pts[:, 1].min()
        x1, y1 = pts[:, 0].max() + 1, pts[:, 1].max() + 1
    frame = union_box(bbox, clip_box(x0, y0, x1, y1, width, height))
    canvas = reframe(mask, bbox, frame)
    offset = np.array([frame[0], frame[1]], np.float64)
    if kind == "stroke":
        local = Stroke(payload.points_xy - offset, payload.radius, payload.label)
        return paint_strokes(canvas, [local]), frame
    region = polygon_mask(payload[0] - offset, canvas.shape)
    return (canvas & ~region if payload[1] else canvas | region), frame

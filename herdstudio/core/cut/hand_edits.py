"""Hand corrections of a cut: a brush or eraser stroke, or a polygon added or cut away.

A cut's mask covers only its box (x, y, w, h) in the photo, so a correction that paints
outside it first grows the box (clipped to the photo) to hold what is painted. The cut
panel applies these at once and replays them over every later GrabCut result, so a
refine never throws a correction away.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from herdstudio.core.cut.strokes import Stroke, paint_strokes, polygon_mask

Box = tuple[int, int, int, int]
HandEdit = tuple[str, Any]
"""``("stroke", Stroke)`` or ``("polygon", (points_xy, subtract))``."""


def clip_box(x0: float, y0: float, x1: float, y1: float, width: int, height: int) -> Box:
    """The integer box (x, y, w, h) covering [x0, x1) x [y0, y1), clipped to the photo."""
    ix0, iy0 = max(0, int(np.floor(x0))), max(0, int(np.floor(y0)))
    ix1, iy1 = min(width, int(np.ceil(x1))), min(height, int(np.ceil(y1)))
    return ix0, iy0, max(0, ix1 - ix0), max(0, iy1 - iy0)


def apply_hand_edit(
    mask: np.ndarray | None, bbox: Box | None, edit: HandEdit, size: tuple[int, int]
) -> tuple[np.ndarray, Box]:
    """One hand correction of a cut, growing its box to hold what is painted.

    Parameters
    ----------
    mask : (h, w) bool ndarray or None
        The cut so far, covering ``bbox``; None for no cut yet.
    bbox : (x, y, w, h) or None
        Where ``mask`` lies in the photo, in pixels (x right, y down).
    edit : ("stroke", Stroke) or ("polygon", (points_xy, subtract))
        A brush (label ``fg``) or eraser (``bg``) stroke in photo pixels, or a polygon
        ``points_xy`` (N, 2) in photo pixels added to the mask (cut away if ``subtract``).
    size : (W, H)
        The photo's size; the grown box stays inside it.

    Returns
    -------
    mask : (h', w') bool ndarray
        The corrected cut, covering the new box.
    bbox : (x, y, w, h)
        The union of the old box and what the edit paints, clipped to the photo.

    Examples
    --------
    >>> square = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)
    >>> mask, bbox = apply_hand_edit(None, None, ("polygon", (square + 10, False)), (64, 48))
    >>> bbox, int(mask.sum())
    ((10, 10, 5, 5), 25)
    """
    kind, payload = edit
    width, height = size
    if kind == "stroke":
        pts, r = payload.points_xy, payload.radius
        (x0, y0), (x1, y1) = pts.min(axis=0) - r, pts.max(axis=0) + r
        extent = (x0, y0, x1, y1)
    else:
        pts = payload[0]
        extent = (pts[:, 0].min(), pts[:, 1].min(), pts[:, 0].max() + 1, pts[:, 1].max() + 1)
    frame = _union(bbox, clip_box(*extent, width, height))
    canvas = _reframe(mask, bbox, frame)
    offset = np.array([frame[0], frame[1]], np.float64)
    if kind == "stroke":
        local = Stroke(payload.points_xy - offset, payload.radius, payload.label)
        canvas = paint_strokes(canvas, [local])
    else:
        region = polygon_mask(payload[0] - offset, canvas.shape)
        canvas = canvas & ~region if payload[1] else canvas | region
    return canvas, frame


def _union(a: Box | None, b: Box) -> Box:
    if a is None or a[2] == 0 or a[3] == 0:
        return b
    x0, y0 = min(a[0], b[0]), min(a[1], b[1])
    x1, y1 = max(a[0] + a[2], b[0] + b[2]), max(a[1] + a[3], b[1] + b[3])
    return x0, y0, x1 - x0, y1 - y0


def _reframe(mask: np.ndarray | None, bbox: Box | None, frame: Box) -> np.ndarray:
    """``mask`` (covering ``bbox``) placed on a False canvas covering ``frame``."""
    out = np.zeros((frame[3], frame[2]), bool)
    if mask is not None and bbox is not None and mask.size:
        dx, dy = bbox[0] - frame[0], bbox[1] - frame[1]
        out[dy : dy + mask.shape[0], dx : dx + mask.shape[1]] = mask
    return out

"""Brush strokes and lasso polygons, rasterised onto masks and GrabCut label maps.

A ``Stroke`` is the path of a round brush: the union of discs of ``radius`` centred on
every point of ``points_xy`` and of the capsules joining consecutive points. Coordinates
are photo pixels in (x, y) with Qt's convention (pixel ``(c, r)`` covers
``[c, c+1) x [r, r+1)``, its centre is ``(c + 0.5, r + 0.5)``), so a point from a mouse
event in scene units can be used as it is. Drawing is sub-pixel (OpenCV fixed point).

Labels follow OpenCV's grabcut sample: ``"bg"``, ``"fg"``, ``"probable_bg"``,
``"probable_fg"`` are keys 0-3 and ``cv2.GC_BGD``, ``GC_FGD``, ``GC_PR_BGD``, ``GC_PR_FGD``.
For the brush and eraser, a foreground label adds to a mask and a background label removes.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np

from herdstudio.core.errors import MaskError

StrokeLabel = Literal["bg", "fg", "probable_bg", "probable_fg"]

LABEL_CODES: dict[str, int] = {
    "bg": cv2.GC_BGD,
    "fg": cv2.GC_FGD,
    "probable_bg": cv2.GC_PR_BGD,
    "probable_fg": cv2.GC_PR_FGD,
}
"""Stroke label -> GrabCut label code (and key in OpenCV's grabcut sample)."""

_SHIFT = 4
"""Fractional bits of OpenCV's fixed-point drawing (1/16 pixel)."""
_LIMIT = 1e6
"""Coordinates are clipped to +-this before drawing so fixed point cannot overflow."""


@dataclass(frozen=True, eq=False)
class Stroke:
    """One brush path: the discs of ``radius`` on its points and the capsules between them.

    Attributes
    ----------
    points_xy : (N, 2) float64 ndarray
        Photo pixels (x, y); read-only. A single (x, y) pair is taken as one point.
    radius : float
        In photo pixels, positive.
    label : {"bg", "fg", "probable_bg", "probable_fg"}

    Raises
    ------
    MaskError
        Points that are not (N, 2) with N >= 1 or not finite, a radius that is not a
        positive number, or an unknown label.
    """

    points_xy: np.ndarray
    radius: float
    label: StrokeLabel

    def __post_init__(self) -> None:
        points = np.array(self.points_xy, dtype=np.float64)
        if points.ndim == 1 and points.size == 2:
            points = points.reshape(1, 2)
        if points.ndim != 2 or points.shape[1] != 2 or len(points) == 0:
            raise MaskError(f"a stroke needs (N, 2) points, got shape {points.shape}")
        if not np.isfinite(points).all():
            raise MaskError("a stroke has a point that is not a finite number")
        radius = float(self.radius)
        if not (np.isfinite(radius) and radius > 0):
            raise MaskError(f"a stroke's radius must be a positive number, got {self.radius!r}")
        if self.label not in LABEL_CODES:
            raise MaskError(
                f"unknown stroke label {self.label!r}: use one of {', '.join(LABEL_CODES)}"
            )
        points.flags.writeable = False
        object.__setattr__(self, "points_xy", points)
        object.__setattr__(self, "radius", radius)

    @property
    def code(self) -> int:
        """The GrabCut label code of this stroke."""
        return LABEL_CODES[self.label]

    @property
    def adds(self) -> bool:
        """True for a foreground label (brush), False for a background one (eraser)."""
        return self.code in (cv2.GC_FGD, cv2.GC_PR_FGD)

    @property
    def is_sure(self) -> bool:
        """True for the sure labels ``"bg"`` and ``"fg"``, which GrabCut never changes."""
        return self.code in (cv2.GC_BGD, cv2.GC_FGD)

    def extent(self) -> tuple[float, float, float, float]:
        """The photo region the stroke covers, as (x0, y0, x1, y1)."""
        lo = self.points_xy.min(axis=0) - self.radius
        hi = self.points_xy.max(axis=0) + self.radius
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def same_as(self, other: Stroke) -> bool:
        """True when ``other`` paints exactly the same path with the same label."""
        return self is other or (
            self.label == other.label
            and self.radius == other.radius
            and np.array_equal(self.points_xy, other.points_xy)
        )


def _fixed(points_xy: np.ndarray, offset: Sequence[float], scale: Sequence[float]) -> np.ndarray:
    """Photo points -> OpenCV fixed-point pixel-centre coordinates of the target array."""
    local = (np.asarray(points_xy, np.float64) - np.asarray(offset, np.float64)) * np.asarray(
        scale, np.float64
    ) - 0.5
    local = np.clip(local, -_LIMIT, _LIMIT)
    return np.round(local * (1 << _SHIFT)).astype(np.int32)


def _draw(
    target: np.ndarray,
    stroke: Stroke,
    value: int,
    offset: Sequence[float],
    scale: Sequence[float],
) -> None:
    """Paint one stroke's swept disc with ``value`` into ``target`` (uint8, in place)."""
    points = _fixed(stroke.points_xy, offset, scale)
    radius_px = max(stroke.radius * float(np.mean(scale)), 0.5)
    radius = round(radius_px * (1 << _SHIFT))
    for x, y in points:
        cv2.circle(target, (int(x), int(y)), radius, value, -1, cv2.LINE_8, _SHIFT)
    for a, b in zip(points[:-1], points[1:], strict=True):
        d = (b - a).astype(np.float64)
        length = float(np.hypot(*d))
        if length == 0:
            continue
        normal = np.array([-d[1], d[0]]) / length * radius
        quad = np.round([a + normal, b + normal, b - normal, a - normal]).astype(np.int32)
        cv2.fillConvexPoly(target, quad, value, cv2.LINE_8, _SHIFT)


def paint_labels(
    labels: np.ndarray,
    strokes: Iterable[Stroke],
    *,
    offset: Sequence[float] = (0.0, 0.0),
    scale: float | Sequence[float] = 1.0,
) -> np.ndarray:
    """A copy of a GrabCut label map with each stroke painted in its label code, in order.

    Parameters
    ----------
    labels : (h, w) uint8 ndarray
        GrabCut label codes (other integer dtypes are converted).
    strokes : iterable of Stroke
        In photo pixels; a later stroke paints over an earlier one.
    offset : (x, y) sequence of float
        The photo position of the map's top-left corner.
    scale : float or (sx, sy) sequence of float
        The map's pixels per photo pixel, so a map at a working resolution can be painted
        with photo-space strokes (the radius is scaled by the mean of sx and sy).

    Returns
    -------
    (h, w) uint8 ndarray
    """
    out = np.array(labels, dtype=np.uint8, copy=True)
    scale_xy = (scale, scale) if np.isscalar(scale) else tuple(scale)
    for stroke in strokes:
        _draw(out, stroke, stroke.code, offset, scale_xy)
    return out


def stroke_footprint(
    shape: tuple[int, int],
    strokes: Iterable[Stroke],
    *,
    offset: Sequence[float] = (0.0, 0.0),
    scale: float | Sequence[float] = 1.0,
) -> np.ndarray:
    """Where any of the strokes paints, as a bool mask of ``shape``.

    Parameters
    ----------
    shape : (h, w) tuple of int
    strokes, offset, scale
        As for ``paint_labels``.

    Returns
    -------
    (h, w) bool ndarray
    """
    out = np.zeros(shape, np.uint8)
    scale_xy = (scale, scale) if np.isscalar(scale) else tuple(scale)
    for stroke in strokes:
        _draw(out, stroke, 1, offset, scale_xy)
    return out.astype(bool)


def paint_strokes(
    mask: np.ndarray, strokes: Iterable[Stroke], *, offset: Sequence[float] = (0.0, 0.0)
) -> np.ndarray:
    """A copy of a bool mask with brush strokes added and eraser strokes removed, in order.

    Foreground labels (``"fg"``, ``"probable_fg"``) add their swept disc, background labels
    remove it; the mask does not grow, so paint outside it is clipped.

    Parameters
    ----------
    mask : (h, w) bool ndarray
    strokes : iterable of Stroke
    offset : (x, y) sequence of float
        The photo position of the mask's top-left corner (a snapshot's mask covers its bbox).

    Returns
    -------
    (h, w) bool ndarray

    Examples
    --------
    >>> blank = np.zeros((5, 7), bool)
    >>> dot = Stroke(np.array([[3.5, 2.5]]), 1.0, "fg")
    >>> paint_strokes(blank, [dot]).astype(int)
    array([[0, 0, 0, 0, 0, 0, 0],
           [0, 0, 0, 1, 0, 0, 0],
           [0, 0, 1, 1, 1, 0, 0],
           [0, 0, 0, 1, 0, 0, 0],
           [0, 0, 0, 0, 0, 0, 0]])
    """
    canvas = np.asarray(mask, dtype=bool).astype(np.uint8)
    for stroke in strokes:
        _draw(canvas, stroke, 1 if stroke.adds else 0, offset, (1.0, 1.0))
    return canvas.astype(bool)


def polygon_mask(
    points_xy: np.ndarray,
    shape: tuple[int, int],
    *,
    offset: Sequence[float] = (0.0, 0.0),
) -> np.ndarray:
    """The filled polygon (lasso) through ``points_xy`` as a bool mask of ``shape`` (H, W).

    Pixels inside the polygon or crossed by its outline are True (OpenCV's ``fillPoly``:
    a polygon through pixel centres covers exactly those pixels and the ones between).

    Parameters
    ----------
    points_xy : (N, 2) float ndarray
        Photo (x, y) vertices.
    shape : (H, W) tuple of int
    offset : (x, y) sequence of float
        The photo position of the mask's top-left corner.

    Returns
    -------
    (H, W) bool ndarray
        All False for fewer than three points or a point that is not finite.
    """
    height, width = (int(v) for v in shape)
    out = np.zeros((height, width), np.uint8)
    points = np.asarray(points_xy, np.float64).reshape(-1, 2)
    if len(points) >= 3 and np.isfinite(points).all():
        cv2.fillPoly(out, [_fixed(points, offset, (1.0, 1.0))], 1, cv2.LINE_8, _SHIFT)
    return out.astype(bool)

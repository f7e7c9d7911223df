"""Corrections that snap to the photo: an edge-following lasso and region strokes.

- ``snap_lasso``: clicks along an outline joined by the cheapest path along the photo's
  edges between them (OpenCV's ``IntelligentScissorsMB``, livewire), as a closed polygon
  for ``strokes.polygon_mask`` / a ``("polygon", ...)`` hand edit.
- ``snap_stroke``: a brush stroke grown to the photo's regions (compact SLIC superpixels
  a few stroke widths across, of a crop around it): every region the stroke covers at
  least ``COVER_SHARE`` of is claimed whole, so one stroke along a leg claims the leg,
  not a row of discs. Regions much larger than the stroke are never claimed (a stroke
  spilling over the background).

Both work on a crop around the input, reduced to at most ``max_side`` pixels, so they
cost the same on a 24 MP photo as on a small one.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from skimage.segmentation import slic

from herdstudio.core.cut.cleanup import crop_to_mask
from herdstudio.core.cut.initial import shrink
from herdstudio.core.cut.strokes import Stroke, stroke_footprint
from herdstudio.core.errors import MaskError

Box = tuple[int, int, int, int]

LASSO_MAX_SIDE = 800
LASSO_MARGIN = 12
"""Photo pixels around the clicks' box that the path may use."""
DETOUR = 1.6
DETOUR_SLACK = 4.0
"""A snapped segment longer than DETOUR x the straight one (+ slack px) went astray."""
STROKE_MAX_SIDE = 200
"""The crop a stroke is snapped on is reduced to this (GUI thread: ~0.05 s)."""
COVER_SHARE = 0.3
"""A region is claimed when the stroke covers at least this share of it ..."""
AREA_CAP = 4.0
"""... and it is at most this many times the stroke's own area."""
REGION_SIDE = 8.0
"""SLIC superpixels about this many stroke radii across (at least ``MIN_REGION`` px) ..."""
MIN_REGION = 10
COMPACTNESS = 20.0
"""... this compact: they follow colour edges but stay small, so a leg joined to a body
of its colour is split into pieces of the leg's own width."""


def _crop(points: np.ndarray, pad: float, shape: tuple[int, int]) -> Box:
    """The photo box (x0, y0, x1, y1) around ``points`` (N, 2) with ``pad`` pixels."""
    height, width = shape
    x0 = max(0, math.floor(points[:, 0].min() - pad))
    y0 = max(0, math.floor(points[:, 1].min() - pad))
    x1 = min(width, math.ceil(points[:, 0].max() + pad) + 1)
    y1 = min(height, math.ceil(points[:, 1].max() + pad) + 1)
    return x0, y0, x1, y1


def _reduced(image: np.ndarray, crop: Box, max_side: int) -> tuple[np.ndarray, float]:
    """The crop (RGB) at most ``max_side`` a side, and its scale (working per photo px)."""
    x0, y0, x1, y1 = crop
    scale = min(1.0, max_side / max(x1 - x0, y1 - y0))
    part = image[y0:y1, x0:x1]
    if scale < 1.0:
        size = (max(1, round((x1 - x0) * scale)), max(1, round((y1 - y0) * scale)))
        part = shrink(part, size)
    return np.ascontiguousarray(part[:, :, :3]), scale


def snap_lasso(
    image: np.ndarray,
    clicks_xy: np.ndarray,
    *,
    closed: bool = True,
    max_side: int = LASSO_MAX_SIDE,
    margin: int = LASSO_MARGIN,
) -> np.ndarray:
    """The path through the clicks along the photo's edges, in photo pixels.

    A segment whose snapped path is more than ``DETOUR`` times the straight line (plus
    ``DETOUR_SLACK`` working pixels) is taken straight instead.

    Parameters
    ----------
    image : (H, W, 3) or (H, W, 4) uint8 ndarray
        The photo, RGB (an alpha channel is ignored).
    clicks_xy : (N, 2) float ndarray
        Photo (x, y) of the clicks, N >= 2.
    closed : bool
        Also join the last click back to the first.
    max_side : int
        The crop around the clicks is reduced to at most this many pixels a side.
    margin : int
        Photo pixels around the clicks' box that the path may use.

    Returns
    -------
    (M, 2) float64 ndarray
        Photo (x, y) at working pixel centres, starting at the first click. Each segment
        leaves out its end point (the next one's start), so an open path (``closed=False``)
        stops one working pixel short of its last click.

    Raises
    ------
    MaskError
        Fewer than two clicks, or a click that is not finite.
    """
    clicks = np.asarray(clicks_xy, np.float64).reshape(-1, 2)
    if len(clicks) < 2 or not np.isfinite(clicks).all():
        raise MaskError("the lasso needs at least two clicks along the outline")
    crop = _crop(clicks, margin, image.shape[:2])
    part, scale = _reduced(image, crop, max_side)
    tool = cv2.segmentation.IntelligentScissorsMB()
    tool.setEdgeFeatureCannyParameters(16, 64)
    tool.setGradientMagnitudeMaxLimit(200)
    tool.applyImage(cv2.cvtColor(part, cv2.COLOR_RGB2BGR))
    h, w = part.shape[:2]
    local = (clicks - crop[:2]) * scale - 0.5  # pixel centres -> working pixel indices
    points = [
        (int(np.clip(round(x), 0, w - 1)), int(np.clip(round(y), 0, h - 1))) for x, y in local
    ]
    pairs = list(zip(points, points[1:] + points[:1] if closed else points[1:], strict=False))
    path = []
    for start, end in pairs:
        tool.buildMap(start)
        contour = tool.getContour(end).reshape(-1, 2)
        if _wanders(contour, start, end):  # along texture, not the outline: go straight
            contour = np.array([start, end])
        path.append(contour[:-1] if len(contour) > 1 else contour)
    joined = np.concatenate(path).astype(np.float64)
    return (joined + 0.5) / scale + np.array(crop[:2], np.float64)  # at pixel centres


def _wanders(contour: np.ndarray, start: tuple[int, int], end: tuple[int, int]) -> bool:
    """True when the snapped path is much longer than the straight line (``DETOUR``)."""
    length = float(np.linalg.norm(np.diff(contour.astype(np.float64), axis=0), axis=1).sum())
    straight = float(np.hypot(end[0] - start[0], end[1] - start[1]))
    return length > DETOUR * straight + DETOUR_SLACK


def snap_stroke(
    image: np.ndarray,
    stroke: Stroke,
    *,
    max_side: int = STROKE_MAX_SIDE,
    cover_share: float = COVER_SHARE,
    area_cap: float = AREA_CAP,
) -> tuple[np.ndarray, Box]:
    """The stroke's footprint grown to the photo regions it covers.

    Parameters
    ----------
    image : (H, W, 3) or (H, W, 4) uint8 ndarray
        The photo, RGB (an alpha channel is ignored).
    stroke : Stroke
        Its label does not matter here (the caller adds or removes the result).
    max_side : int
        The crop around the stroke is reduced to at most this many pixels a side.
    cover_share : float
        A region is claimed when the stroke covers at least this share of it ...
    area_cap : float
        ... and it is at most this many times the stroke's own area (in working pixels).

    Returns
    -------
    mask : (h, w) bool ndarray
        The claimed regions and the stroke's exact footprint.
    bbox : (x, y, w, h) tuple of int
        Where ``mask`` sits in the photo.
    """
    shape = image.shape[:2]
    pad = 3 * stroke.radius + 8
    crop = _crop(np.asarray(stroke.points_xy), pad, shape)
    part, scale = _reduced(image, crop, max_side)
    side = max(MIN_REGION, REGION_SIDE * stroke.radius * scale)
    count = max(4, round(part.shape[0] * part.shape[1] / side**2))
    regions = slic(part, n_segments=count, compactness=COMPACTNESS, sigma=0.5, start_label=0)
    h, w = regions.shape
    local = Stroke(
        (np.asarray(stroke.points_xy) - crop[:2]) * scale,
        max(0.5, stroke.radius * scale),
        stroke.label,
    )
    footprint = stroke_footprint((h, w), [local])
    count = int(regions.max()) + 1
    area = np.bincount(regions.ravel(), minlength=count)
    covered = np.bincount(regions[footprint], minlength=count)
    cap = area_cap * max(1, int(footprint.sum()))
    claimed = (covered >= cover_share * np.maximum(area, 1)) & (area <= cap)
    grown = claimed[regions] | footprint
    x0, y0, x1, y1 = crop
    full = cv2.resize(grown.astype(np.uint8), (x1 - x0, y1 - y0), interpolation=cv2.INTER_NEAREST)
    exact = stroke_footprint((y1 - y0, x1 - x0), [_shifted(stroke, crop)])
    return crop_to_mask(full.astype(bool) | exact, offset=(x0, y0))


def _shifted(stroke: Stroke, crop: Box) -> Stroke:
    return Stroke(np.asarray(stroke.points_xy) - crop[:2], stroke.radius, stroke.label)


def outline(mask: np.ndarray, bbox: Box) -> np.ndarray:
    """The outer outline of ``mask``'s largest piece, at photo pixel centres.

    For a ``("polygon", ...)`` hand edit: ``polygon_mask`` of it gives the piece, holes
    filled.

    Parameters
    ----------
    mask : (h, w) bool ndarray
    bbox : (x, y, w, h) tuple of int
        Where ``mask`` sits in the photo.

    Returns
    -------
    (N, 2) float64 ndarray
        Photo (x, y); (0, 2) for an empty mask.
    """
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return np.zeros((0, 2), np.float64)
    largest = max(contours, key=cv2.contourArea).reshape(-1, 2).astype(np.float64)
    return largest + np.array(bbox[:2], np.float64) + 0.5

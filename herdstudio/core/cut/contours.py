"""Silhouette contours: the outer boundary of a mask, resampled uniformly by arc length.

The shape distance (``shape_context``) sees a snapshot as ``n`` points on the outer
contour of the mask's largest piece, spaced evenly along the boundary (the report's
"uniformly sampled" points, Fig. 4, done exactly rather than by a minimum spacing).
Holes are ignored; other pieces are dropped with a ``MaskPiecesWarning`` so that a stray
blob or a second animal in the mask never goes unnoticed.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import cv2
import numpy as np

from herdstudio.core.errors import MaskError

MIN_PIXELS = 16
"""Smallest largest-piece area (pixels) that still has a usable contour."""


class MaskPiecesWarning(UserWarning):
    """A mask had more than one piece; only the largest one is used."""


@dataclass(frozen=True, slots=True)
class Contour:
    """A resampled outer contour: ``points_xy`` (n, 2) float64 in (x, y), closed implicitly.

    ``pieces`` is the number of 8-connected pieces in the mask and ``dropped_pixels`` the
    pixel count of all pieces but the largest.
    """

    points_xy: np.ndarray
    perimeter: float
    pieces: int
    dropped_pixels: int


def largest_piece(mask: np.ndarray, *, name: str = "mask") -> tuple[np.ndarray, int, int]:
    """The largest 8-connected piece of ``mask``, the number of pieces, the pixels dropped.

    Raises ``MaskError`` for a mask that is not 2-D, empty, or whose largest piece has
    fewer than ``MIN_PIXELS`` pixels.
    """
    mask = np.asarray(mask)
    if mask.ndim != 2:
        raise MaskError(f"{name}: a mask must be 2-D, got shape {mask.shape}")
    binary = np.ascontiguousarray(mask != 0, dtype=np.uint8)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(binary, connectivity=8)
    if count <= 1:
        raise MaskError(f"{name}: the mask is empty (no animal pixel)")
    areas = stats[1:, cv2.CC_STAT_AREA]
    best = int(np.argmax(areas))
    if areas[best] < MIN_PIXELS:
        raise MaskError(
            f"{name}: the mask is too small ({int(areas[best])} pixels in its largest piece; "
            f"at least {MIN_PIXELS} are needed)"
        )
    dropped = int(areas.sum() - areas[best])
    return labels == best + 1, int(count - 1), dropped


def outer_boundaries(mask: np.ndarray) -> list[np.ndarray]:
    """The outer boundary of every piece (pieces inside holes too) as (m, 2) float64 (x, y)."""
    padded = np.pad(np.asarray(mask != 0, dtype=np.uint8), 1)  # border pieces stay closed
    contours, hierarchy = cv2.findContours(padded, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    if hierarchy is None:
        return []
    return [
        c[:, 0, :].astype(np.float64) - 1.0
        for c, h in zip(contours, hierarchy[0], strict=True)
        if h[3] < 0
    ]


def resample_closed(points_xy: np.ndarray, n: int) -> tuple[np.ndarray, float]:
    """``n`` points spaced evenly by arc length along a closed polyline, and its length."""
    closed = np.vstack([points_xy, points_xy[:1]])
    seg = np.hypot(*np.diff(closed, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    perimeter = float(arc[-1])
    targets = np.arange(n) * (perimeter / n)
    x = np.interp(targets, arc, closed[:, 0])
    y = np.interp(targets, arc, closed[:, 1])
    return np.column_stack([x, y]), perimeter


def sample_contour(mask: np.ndarray, n_points: int = 100, *, name: str = "mask") -> Contour:
    """``n_points`` points evenly spaced along the outer contour of the mask's largest piece.

    Other pieces are dropped with a ``MaskPiecesWarning`` naming ``name``; an empty or too
    small mask raises ``MaskError``.

    Parameters
    ----------
    mask : (H, W) bool ndarray
        The silhouette, True = the animal.
    n_points : int
        How many points to sample.
    name : str
        What to call the mask in warnings and errors.

    Returns
    -------
    Contour
        ``points_xy`` (n_points, 2) float64 in (x, y) pixel coordinates, x right and y
        down, evenly spaced by arc length; ``perimeter`` in pixels.

    Raises
    ------
    MaskError
        An empty or too small mask.

    Examples
    --------
    >>> square = np.pad(np.ones((10, 10), bool), 2)
    >>> contour = sample_contour(square, 4)
    >>> contour.points_xy.shape, contour.perimeter, contour.pieces
    ((4, 2), 36.0, 1)
    """
    if n_points < 3:
        raise ValueError(f"n_points must be at least 3, got {n_points}")
    mask = np.asarray(mask)
    if mask.ndim != 2:
        raise MaskError(f"{name}: a mask must be 2-D, got shape {mask.shape}")
    outer = outer_boundaries(mask)
    if len(outer) == 1 and np.count_nonzero(mask) >= MIN_PIXELS:
        boundary, pieces, dropped = outer[0], 1, 0  # the common case, without labelling
    else:
        piece, pieces, dropped = largest_piece(mask, name=name)
        boundary = max(outer_boundaries(piece), key=len)
    if pieces > 1:
        share = 100.0 * dropped / np.count_nonzero(mask)
        warnings.warn(
            f"{name}: the mask has {pieces} separate pieces; only the largest is used "
            f"({dropped} pixels, {share:.1f}% of the mask, left out)",
            MaskPiecesWarning,
            stacklevel=2,
        )
    points, perimeter = resample_closed(boundary, n_points)
    return Contour(points, perimeter, pieces, dropped)

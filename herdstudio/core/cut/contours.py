"""Silhouette contours: the outer boundary of a mask, resampled uniformly by arc length.

The shape distance (``shape_context``) sees a snapshot as ``n`` points on the outer
contour of its mask, spaced evenly along the boundary (the report's "uniformly sampled"
points, Fig. 4, done exactly rather than by a minimum spacing). Holes are ignored. A
mask in several pieces (an animal split by a branch or by another animal's leg) keeps
every piece of at least ``MIN_PIECE_SHARE`` of its area for the shape: the points are
shared among the pieces' outlines by length, so the shape compared is the one the
sprite shows, not its largest half. Smaller specks are left out (``dropped_pixels``);
the snapshot list flags a mask in pieces (``accept.shape_flags``).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from herdstudio.core.errors import MaskError

MIN_PIXELS = 16
"""Smallest largest-piece area (pixels) that still has a usable contour."""
MIN_PIECE_SHARE = 0.02
"""Pieces under this share of the mask's area are specks: left out of the shape, and not
counted as pieces by the snapshot flag."""


@dataclass(frozen=True, slots=True)
class Contour:
    """A resampled outer contour, closed implicitly (the last point joins the first).

    Attributes
    ----------
    points_xy : (n, 2) float64 ndarray
        (x, y) pixel coordinates, evenly spaced by arc length.
    perimeter : float
        Length in pixels of the outlines sampled.
    pieces : int
        The number of 8-connected pieces in the mask.
    dropped_pixels : int
        Pixels of the pieces left out of the shape (specks under ``MIN_PIECE_SHARE``).
    """

    points_xy: np.ndarray
    perimeter: float
    pieces: int
    dropped_pixels: int


def largest_piece(mask: np.ndarray, *, name: str = "mask") -> tuple[np.ndarray, int, int]:
    """The largest 8-connected piece of ``mask``, the number of pieces, the pixels dropped.

    Parameters
    ----------
    mask : (H, W) ndarray
        Any dtype; nonzero = the animal.
    name : str
        What to call the mask in errors.

    Returns
    -------
    piece : (H, W) bool ndarray
        The largest piece alone.
    pieces : int
        How many pieces ``mask`` has.
    dropped : int
        The pixels of all the other pieces.

    Raises
    ------
    MaskError
        A mask that is not 2-D, is empty, or whose largest piece has fewer than
        ``MIN_PIXELS`` pixels.
    """
    mask = np.asarray(mask)
    if mask.ndim != 2:
        raise MaskError(f"{name}: a mask must be 2-D, got shape {mask.shape}")
    labels, areas = _pieces(mask, name)
    best = int(np.argmax(areas))
    dropped = int(areas.sum() - areas[best])
    return labels == best + 1, len(areas), dropped


def _pieces(mask: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
    """The 8-connected pieces' labels (1, 2, ...) and areas; refuses an empty or too small
    mask (``largest_piece``'s errors)."""
    binary = np.ascontiguousarray(mask != 0, dtype=np.uint8)
    count, labels = cv2.connectedComponents(binary, connectivity=8)  # 3x faster than stats
    if count <= 1:
        raise MaskError(f"{name}: the mask is empty (no animal pixel)")
    areas = np.bincount(labels.ravel(), minlength=count)[1:]
    if areas.max() < MIN_PIXELS:
        raise MaskError(
            f"{name}: the mask is too small ({int(areas.max())} pixels in its largest piece; "
            f"at least {MIN_PIXELS} are needed)"
        )
    return labels, areas


def outer_boundaries(mask: np.ndarray) -> list[np.ndarray]:
    """The outer boundary of every piece (pieces inside holes too) as (m, 2) float64 (x, y).

    Parameters
    ----------
    mask : (H, W) ndarray
        Any dtype; nonzero = the animal. Pieces touching the border get closed outlines.

    Returns
    -------
    list of (m, 2) float64 ndarray
        One closed polyline per piece (the pixel centres on its edge), in OpenCV's order;
        empty for an empty mask.
    """
    padded, x0, y0 = _padded_crop(mask)
    contours, hierarchy = cv2.findContours(padded, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    if hierarchy is None:
        return []
    origin = np.array([x0 - 1.0, y0 - 1.0])
    return [
        c[:, 0, :].astype(np.float64) + origin
        for c, h in zip(contours, hierarchy[0], strict=True)
        if h[3] < 0
    ]


def _padded_crop(mask: np.ndarray) -> tuple[np.ndarray, int, int]:
    """The mask's bounding box as uint8 0/1 with a 1-pixel zero border, and the box's corner.

    Cropping keeps the pixels' raster order, so ``findContours`` traces the same outlines
    from the same starting pixels as on the whole mask (only shifted), at the box's cost.
    """
    mask = np.asarray(mask)
    binary = np.ascontiguousarray(mask if mask.dtype == np.bool_ else mask != 0).view(np.uint8)
    x0, y0, w, h = cv2.boundingRect(binary)
    padded = np.zeros((h + 2, w + 2), np.uint8)
    padded[1:-1, 1:-1] = binary[y0 : y0 + h, x0 : x0 + w]
    return padded, x0, y0


def resample_closed(points_xy: np.ndarray, n: int) -> tuple[np.ndarray, float]:
    """``n`` points spaced evenly by arc length along a closed polyline, and its length.

    Parameters
    ----------
    points_xy : (m, 2) float ndarray
        The polyline; its last point joins its first.
    n : int

    Returns
    -------
    points : (n, 2) float64 ndarray
        Starting at ``points_xy[0]``.
    perimeter : float
        The closed polyline's length.

    Examples
    --------
    >>> square = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
    >>> points, length = resample_closed(square, 8)
    >>> length, points[:3].tolist()
    (16.0, [[0.0, 0.0], [2.0, 0.0], [4.0, 0.0]])
    """
    closed = np.vstack([points_xy, points_xy[:1]])
    seg = np.hypot(*np.diff(closed, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    perimeter = float(arc[-1])
    targets = np.arange(n) * (perimeter / n)
    x = np.interp(targets, arc, closed[:, 0])
    y = np.interp(targets, arc, closed[:, 1])
    return np.column_stack([x, y]), perimeter


def sample_contour(mask: np.ndarray, n_points: int = 100, *, name: str = "mask") -> Contour:
    """``n_points`` points evenly spaced along the outer contours of the mask's pieces.

    Every piece of at least ``MIN_PIECE_SHARE`` of the mask gets points in proportion to
    its outline's length; smaller specks are left out. An empty or too small mask raises
    ``MaskError``.

    Parameters
    ----------
    mask : (H, W) bool ndarray
        The silhouette, True = the animal.
    n_points : int
        How many points to sample.
    name : str
        What to call the mask in errors.

    Returns
    -------
    Contour
        ``points_xy`` (n_points, 2) float64 in (x, y) pixel coordinates, x right and y
        down, evenly spaced by arc length (piece after piece, largest first);
        ``perimeter`` in pixels (all the pieces kept).

    Raises
    ------
    MaskError
        A mask that is not 2-D, empty, or too small.
    ValueError
        ``n_points`` under 3.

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
        points, perimeter = resample_closed(outer[0], n_points)  # the common case
        return Contour(points, perimeter, 1, 0)
    crop, x0, y0 = _padded_crop(mask)  # the same pieces and outlines, shifted
    boundaries, pieces, dropped = _kept_boundaries(crop, name)
    boundaries = [b + np.array([x0 - 1.0, y0 - 1.0]) for b in boundaries]
    points, perimeter = resample_pieces(boundaries, n_points)
    return Contour(points, perimeter, pieces, dropped)


def _kept_boundaries(mask: np.ndarray, name: str) -> tuple[list[np.ndarray], int, int]:
    """The outer boundary of each piece of at least ``MIN_PIECE_SHARE`` of the mask,
    largest piece first; the number of pieces; the pixels of the specks left out.
    An empty or too small mask raises ``MaskError``."""
    labels, areas = _pieces(mask, name)
    keep = [int(i) for i in np.argsort(-areas, kind="stable")]
    keep = [i for i in keep if areas[i] >= MIN_PIECE_SHARE * areas.sum()] or keep[:1]
    boundaries = [max(outer_boundaries(labels == i + 1), key=len) for i in keep]
    dropped = int(areas.sum() - areas[keep].sum())
    return boundaries, len(areas), dropped


def resample_pieces(boundaries: list[np.ndarray], n: int) -> tuple[np.ndarray, float]:
    """``n`` points over several closed polylines, shared by length, and the total length.

    Each polyline gets at least one point, evenly spaced along it; with fewer points than
    polylines, only the ``n`` longest get one (the total still counts them all).

    Parameters
    ----------
    boundaries : list of (m, 2) float ndarray
        Closed polylines, as from ``outer_boundaries``.
    n : int
        At least 1.

    Returns
    -------
    points : (n, 2) float64 ndarray
        Polyline after polyline, in the order of ``boundaries``.
    total : float
        The summed length of the polylines.
    """
    lengths = np.array([resample_closed(b, 1)[1] for b in boundaries])
    total = float(lengths.sum())
    if n < len(boundaries):  # a point each for the longest, in their order
        keep = sorted(int(i) for i in np.argsort(-lengths, kind="stable")[:n])
        boundaries, lengths = [boundaries[i] for i in keep], lengths[keep]
    share = lengths / max(float(lengths.sum()), 1e-9) * n
    counts = np.maximum(np.floor(share).astype(int), 1)
    while counts.sum() > n:
        counts[int(np.argmax(counts))] -= 1
    for i in np.argsort(-(share - np.floor(share)), kind="stable")[: n - counts.sum()]:
        counts[i] += 1
    parts = [resample_closed(b, int(c))[0] for b, c in zip(boundaries, counts, strict=True)]
    return np.vstack(parts), total

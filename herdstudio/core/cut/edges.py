"""Bringing a working-resolution GrabCut mask back to the photo's resolution.

GrabCut runs on a crop reduced to at most ``max_side`` pixels, so a 24-megapixel photo's
mask comes back 10-20x coarser than the photo. The mask is resampled (bilinear, so edges
are smooth rather than blocky) onto a *refine grid* over the animal's box, at full
resolution when that box has at most ``REFINE_MAX_PIXELS`` pixels and coarser otherwise.
Where the resampled mask is uncertain -- within one working pixel of the boundary -- a
guided filter (He et al. 2010) whose guide is the photo's luminance snaps the edge to the
photo's edges; elsewhere the resampled mask stands, so the filter can move an edge by up
to a working pixel but cannot erase a thin leg. The result is resampled to full resolution
and thresholded. The cost is bounded by ``REFINE_MAX_PIXELS`` plus a few byte-wide passes
over the box, whatever the photo size. A photo small enough to be cut at full resolution
keeps GrabCut's own edges.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

REFINE_MAX_PIXELS = 1_000_000
"""At most this many pixels in the refine grid (still 3x finer each way than the working
image on a 24 MP photo; the guided filter costs ~60 ms there)."""
GUIDE_RADIUS = 2.0
"""Guided-filter radius in working pixels (so it spans the resampling blur)."""
GUIDE_EPS = 1e-3
"""Guided-filter regulariser for a guide scaled to [0, 1]: edges weaker than ~3% are smoothed."""

Box = tuple[int, int, int, int]


def refine_region(fg_box: Box, crop: Box, scale_xy: tuple[float, float]) -> Box:
    """The photo box to rebuild: the working mask's box in photo pixels with room for the filter.

    Parameters
    ----------
    fg_box : (x0, y0, x1, y1) tuple of int
        The working mask's foreground box, in working pixels.
    crop : (x0, y0, x1, y1) tuple of int
        The photo box the working image covers.
    scale_xy : (sx, sy) tuple of float
        Working pixels per photo pixel.

    Returns
    -------
    (x0, y0, x1, y1) tuple of int
        Photo pixels, grown by the guided filter's reach and clipped to ``crop``.
    """
    sx, sy = scale_xy
    cx0, cy0, cx1, cy1 = crop
    pad_x = math.ceil((1 + 2 * GUIDE_RADIUS) / sx)
    pad_y = math.ceil((1 + 2 * GUIDE_RADIUS) / sy)
    return (
        max(cx0, math.floor(cx0 + fg_box[0] / sx) - pad_x),
        max(cy0, math.floor(cy0 + fg_box[1] / sy) - pad_y),
        min(cx1, math.ceil(cx0 + fg_box[2] / sx) + pad_x),
        min(cy1, math.ceil(cy0 + fg_box[3] / sy) + pad_y),
    )


def _gray(image: np.ndarray, region: Box, size: tuple[int, int]) -> np.ndarray:
    """The region's luminance at ``size`` (w, h)."""
    x0, y0, x1, y1 = region
    patch = image[y0:y1, x0:x1]
    code = cv2.COLOR_RGBA2GRAY if patch.shape[2] == 4 else cv2.COLOR_RGB2GRAY
    gray = cv2.cvtColor(patch, code)
    if (gray.shape[1], gray.shape[0]) != size:
        gray = cv2.resize(gray, size, interpolation=cv2.INTER_AREA)
    return gray


def full_resolution_mask(
    image: np.ndarray,
    fg: np.ndarray,
    crop: Box,
    scale_xy: tuple[float, float],
    region: Box,
) -> np.ndarray:
    """The photo-resolution mask of ``region`` (x0, y0, x1, y1) from the working mask ``fg``.

    Parameters
    ----------
    image : (H, W, 3) or (H, W, 4) uint8 ndarray
        The photo, RGB or RGBA (its luminance guides the edges).
    fg : (h, w) bool ndarray
        The working-resolution mask.
    crop : (x0, y0, x1, y1) tuple of int
        The photo box ``fg`` covers.
    scale_xy : (sx, sy) tuple of float
        Working pixels per photo pixel.
    region : (x0, y0, x1, y1) tuple of int
        The photo box to rebuild, as from ``refine_region``.

    Returns
    -------
    (y1 - y0, x1 - x0) bool ndarray
        The mask of ``region`` at photo resolution.
    """
    x0, y0, x1, y1 = region
    width, height = x1 - x0, y1 - y0
    sx, sy = scale_xy
    grid = min(1.0, math.sqrt(REFINE_MAX_PIXELS / (width * height)))
    grid = max(grid, sx, sy)
    size = (max(1, round(width * grid)), max(1, round(height * grid)))
    tx, ty = size[0] / width, size[1] / height
    # refine-grid pixel (u, v) -> working pixel (x', y'), both at pixel centres
    ax, ay = sx / tx, sy / ty
    warp = np.array(
        [
            [ax, 0.0, (x0 - crop[0]) * sx + 0.5 * ax - 0.5],
            [0.0, ay, (y0 - crop[1]) * sy + 0.5 * ay - 0.5],
        ]
    )
    soft = cv2.warpAffine(
        fg.astype(np.float32),
        warp,
        size,
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_REPLICATE,
    )
    uncertain = (soft > 0.01) & (soft < 0.99)  # within a working pixel of the boundary
    if uncertain.any():
        guide = _gray(image, region, size).astype(np.float32) / 255.0
        radius = max(2, round(GUIDE_RADIUS * tx / sx))
        refined = cv2.ximgproc.guidedFilter(guide, soft, radius, GUIDE_EPS)
        soft = np.where(uncertain, refined, soft)
    if size == (width, height):
        return soft > 0.5
    level = np.clip(soft * 255.0 + 0.5, 0, 255).astype(np.uint8)
    return cv2.resize(level, (width, height), interpolation=cv2.INTER_LINEAR) > 127

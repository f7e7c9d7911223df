"""The canvas of a view's sprites: cut-outs cropped from the photo, one layout, placement.

A ``Cut`` is a snapshot's cut-out in its own crop pixels (mirrored when the snapshot is
flipped), with the anchor and size ``sprites`` gives it; ``layout`` finds the canvas and
the common anchor every scaled cut fits around, ``place`` scales a cut about its anchor
onto that anchor and feathers its alpha inward (``feather_alpha``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from herdstudio.core.errors import ExportError
from herdstudio.core.project.model import Snapshot

SILHOUETTE_RGB = (48, 44, 40)
"""Colour of silhouette sprites (a view without its photo)."""


@dataclass(frozen=True, slots=True)
class Cut:
    """A snapshot's cut-out before placement, in its own (oriented) crop pixels.

    Points are in edge coordinates (pixel (i, j) covers [i, i+1] x [j, j+1]), in which
    mirroring is ``x -> width - x`` and resizing is a plain scale.

    Attributes
    ----------
    rgb : (h, w, 3) uint8 ndarray
    alpha : (h, w) float32 ndarray
        In [0, 1].
    anchor_xy : (float, float)
        The alignment point (set by ``sprites``).
    box : (float, float, float, float)
        The tight mask extent x0, y0, x1, y1 in crop pixels.
    size : float
        The body size used to bring frames to one size (set by ``sprites``).
    """

    rgb: np.ndarray  # uint8 (h, w, 3)
    alpha: np.ndarray  # float32 (h, w) in [0, 1]
    anchor_xy: tuple[float, float]
    box: tuple[float, float, float, float]  # tight mask extent x0, y0, x1, y1 in crop pixels
    size: float


def cut_out(photo: np.ndarray | None, snap: Snapshot, margin: int) -> Cut:
    """Crop the photo around the snapshot with a margin; mask as alpha; mirror if flipped.

    Parameters
    ----------
    photo : (H, W, 3) or (H, W, 4) uint8 ndarray or None
        The view's photo; None gives a flat silhouette colour. A photo's own alpha
        multiplies the mask.
    snap : Snapshot
    margin : int
        Pixels added on every side.

    Returns
    -------
    Cut
        With anchor (0, 0) and size 1, set afterwards by ``sprites``.
    """
    x, y, w, h = snap.bbox
    mask = np.pad(snap.mask, margin).astype(np.float32)
    if photo is None:
        rgb = np.empty(mask.shape + (3,), np.uint8)
        rgb[:] = SILHOUETTE_RGB
    else:
        rgb, photo_alpha = _crop(photo, x - margin, y - margin, w + 2 * margin, h + 2 * margin)
        if photo_alpha is not None:
            mask *= photo_alpha
    rows, cols = np.nonzero(snap.mask)
    if rows.size == 0:
        box = (margin, margin, margin + w, margin + h)
    else:
        box = (
            cols.min() + margin,
            rows.min() + margin,
            cols.max() + 1 + margin,
            rows.max() + 1 + margin,
        )
    width = mask.shape[1]
    if snap.flipped:
        rgb, mask = rgb[:, ::-1], mask[:, ::-1]
        box = (width - box[2], box[1], width - box[0], box[3])
    return Cut(
        np.ascontiguousarray(rgb),
        np.ascontiguousarray(mask),
        (0.0, 0.0),
        tuple(float(v) for v in box),
        1.0,
    )


def _crop(
    photo: np.ndarray, x: int, y: int, w: int, h: int
) -> tuple[np.ndarray, np.ndarray | None]:
    """The (h, w) window of the photo at (x, y), edge pixels repeated outside the photo."""
    height, width = photo.shape[:2]
    pad = ((max(0, -y), max(0, y + h - height)), (max(0, -x), max(0, x + w - width)), (0, 0))
    x0, y0 = max(0, x), max(0, y)
    window = photo[y0 : min(height, y + h), x0 : min(width, x + w)]
    if window.size == 0:
        raise ExportError(f"a snapshot's bbox {(x, y, w, h)} lies outside its photo")
    window = np.pad(window, pad, mode="edge")
    alpha = window[..., 3].astype(np.float32) / 255.0 if window.shape[2] == 4 else None
    return np.ascontiguousarray(window[..., :3]), alpha


def size_factors(cuts: Sequence[Cut], normalize: bool) -> np.ndarray:
    """Per-frame factors bringing each animal to the cycle's median size.

    Parameters
    ----------
    cuts : sequence of Cut
    normalize : bool
        False (or any size <= 0) gives all ones: the photo's sizes are kept.

    Returns
    -------
    (N,) float ndarray
    """
    sizes = np.array([cut.size for cut in cuts], dtype=np.float64)
    if not normalize or np.any(sizes <= 0):
        return np.ones(len(cuts))
    return float(np.median(sizes)) / sizes


def layout(
    cuts: Sequence[Cut], scales: np.ndarray, *, pad: int, max_side: int | None
) -> tuple[float, tuple[int, int], tuple[float, float]]:
    """Overall scale, canvas size and common anchor so every scaled frame fits.

    Parameters
    ----------
    cuts : sequence of Cut
    scales : (N,) float ndarray
        Each frame's scale (``size_factors``).
    pad : int
        Transparent pixels around the frames.
    max_side : int or None
        The longest canvas side allowed; the overall scale shrinks to fit it.

    Returns
    -------
    base : float
        The overall scale.
    canvas : (int, int)
        (w, h).
    anchor : (float, float)
        Where every frame's anchor lands, canvas edge coordinates.
    """
    left = max((c.anchor_xy[0] - c.box[0]) * s for c, s in zip(cuts, scales, strict=True))
    right = max((c.box[2] - c.anchor_xy[0]) * s for c, s in zip(cuts, scales, strict=True))
    top = max((c.anchor_xy[1] - c.box[1]) * s for c, s in zip(cuts, scales, strict=True))
    bottom = max((c.box[3] - c.anchor_xy[1]) * s for c, s in zip(cuts, scales, strict=True))
    left, top = max(left, 0.0), max(top, 0.0)
    right, bottom = max(right, 0.0), max(bottom, 0.0)
    base = 1.0
    extent = max(left + right, top + bottom, 1.0)
    if max_side is not None and extent + 2 * pad > max_side:
        base = max(max_side - 2 * pad, 1) / extent
    width = int(np.ceil((left + right) * base)) + 2 * pad
    height = int(np.ceil((top + bottom) * base)) + 2 * pad
    anchor = (round(float(left * base + pad), 3), round(float(top * base + pad), 3))
    return base, (width, height), anchor


def place(
    cut: Cut,
    scale: float,
    anchor_xy: tuple[float, float],
    canvas: tuple[int, int],
    feather: float,
) -> np.ndarray:
    """Scale the cut-out about its anchor onto the canvas anchor; feather the alpha inside.

    Parameters
    ----------
    cut : Cut
    scale : float
    anchor_xy : (float, float)
        The canvas anchor.
    canvas : (int, int)
        (w, h).
    feather : float
        Pixels of the inward alpha ramp (``feather_alpha``).

    Returns
    -------
    (h, w, 4) uint8 ndarray
        RGBA, the photo's edge pixels replicated under alpha 0.
    """
    rgb, alpha, (ax, ay) = cut.rgb, cut.alpha, cut.anchor_xy
    if scale < 0.5:  # area-average first so a strong reduction does not alias
        pre = scale * 1.5
        size = (max(1, round(rgb.shape[1] * pre)), max(1, round(rgb.shape[0] * pre)))
        fx, fy = size[0] / rgb.shape[1], size[1] / rgb.shape[0]
        rgb = cv2.resize(rgb, size, interpolation=cv2.INTER_AREA)
        alpha = cv2.resize(alpha, size, interpolation=cv2.INTER_AREA)
        ax, ay, scale = ax * fx, ay * fy, scale / fx
    # q = scale * (p - a) + anchor in edge coordinates; OpenCV samples at pixel centres
    tx = scale * (0.5 - ax) + anchor_xy[0] - 0.5
    ty = scale * (0.5 - ay) + anchor_xy[1] - 0.5
    matrix = np.array([[scale, 0, tx], [0, scale, ty]])
    out_rgb = cv2.warpAffine(
        rgb, matrix, canvas, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
    )
    out_alpha = cv2.warpAffine(alpha, matrix, canvas, flags=cv2.INTER_LINEAR, borderValue=0.0)
    out_alpha = feather_alpha(out_alpha, feather)
    return np.dstack([out_rgb, np.round(np.clip(out_alpha, 0, 1) * 255).astype(np.uint8)])


def feather_alpha(alpha: np.ndarray, feather: float) -> np.ndarray:
    """Soften a [0, 1] alpha inward: a linear ramp over ``2 * feather`` pixels inside the edge.

    The ramp lies inside the mask, so no background colour from the photo bleeds into the
    sprite's edge.

    Parameters
    ----------
    alpha : (H, W) float32 ndarray
    feather : float
        ``<= 0`` returns ``alpha`` unchanged.

    Returns
    -------
    (H, W) float32 ndarray
    """
    if feather <= 0:
        return alpha
    inside = (alpha > 0.5).astype(np.uint8)
    if not inside.any():
        return alpha
    distance = cv2.distanceTransform(inside, cv2.DIST_L2, 3)
    ramp = np.clip(distance / (2.0 * feather), 0.0, 1.0)
    return np.minimum(alpha, ramp.astype(np.float32))

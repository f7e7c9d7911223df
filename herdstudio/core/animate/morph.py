"""In-betweens of two sprites: a cross-dissolve, or a thin-plate-spline morph.

The morph matches the two silhouettes' outlines point for point (both resampled evenly
by ``contours.sample_contour``, then aligned by the cyclic shift that brings them
closest), moves those points a fraction ``t`` of the way, warps each sprite onto the
intermediate outline with a thin-plate spline, and dissolves the two warped sprites.
That is the in-betweening of published reimplementations of Xu et al.; a dissolve is
the cheap fallback, used automatically where an outline cannot be found.

Sprites are uint8 (H, W, 4) RGBA of one size (one view's canvas). Blends are done on
premultiplied colour, so transparent pixels never darken an edge.
"""

from __future__ import annotations

import warnings
from typing import Literal

import cv2
import numpy as np

from herdstudio.core.cut.contours import sample_contour
from herdstudio.core.errors import HerdstudioError, MaskError

MorphMethod = Literal["dissolve", "morph"]


def cross_dissolve(a: np.ndarray, b: np.ndarray, t: float) -> np.ndarray:
    """``(1 - t) * a + t * b`` on premultiplied RGBA.

    Parameters
    ----------
    a, b : (H, W, 4) uint8 ndarray
        Sprites of one canvas size.
    t : float
        Clipped to [0, 1].

    Returns
    -------
    (H, W, 4) uint8 ndarray
    """
    _check_pair(a, b)
    t = float(np.clip(t, 0.0, 1.0))
    fa, fb = a.astype(np.float32) / 255.0, b.astype(np.float32) / 255.0
    alpha = (1 - t) * fa[..., 3:] + t * fb[..., 3:]
    color = (1 - t) * fa[..., :3] * fa[..., 3:] + t * fb[..., :3] * fb[..., 3:]
    color = np.divide(color, alpha, out=np.zeros_like(color), where=alpha > 1e-6)
    out = np.concatenate([color, alpha], axis=2)
    return np.round(np.clip(out, 0, 1) * 255).astype(np.uint8)


def _check_pair(a: np.ndarray, b: np.ndarray) -> None:
    if a.shape != b.shape or a.ndim != 3 or a.shape[2] != 4:
        raise HerdstudioError(
            f"in-betweens need two RGBA sprites of one size, got {a.shape} and {b.shape}"
        )


def align_cyclic(points_a: np.ndarray, points_b: np.ndarray) -> np.ndarray:
    """``points_b`` rolled so that point i matches point i of ``points_a`` best.

    The shift minimises the summed squared distance after centring each outline on its
    centroid.

    Parameters
    ----------
    points_a, points_b : (n, 2) float ndarray
        Closed outlines in the same winding order.

    Returns
    -------
    (n, 2) float ndarray

    Raises
    ------
    ValueError
        For outlines of different lengths.

    Examples
    --------
    >>> square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    >>> align_cyclic(square, np.roll(square, 1, axis=0)).tolist() == square.tolist()
    True
    """
    if points_a.shape != points_b.shape:
        raise ValueError("outlines must have the same number of points")
    a = points_a - points_a.mean(axis=0)
    b = points_b - points_b.mean(axis=0)
    n = len(a)
    costs = [float(np.sum((a - np.roll(b, -k, axis=0)) ** 2)) for k in range(n)]
    return np.roll(points_b, -int(np.argmin(costs)), axis=0)


class Morph:
    """A thin-plate-spline morph between two sprites, set up once, evaluated at any t.

    The canvas border is pinned so the far background stays still.

    Parameters
    ----------
    a, b : (H, W, 4) uint8 ndarray
        Sprites of one canvas size.
    n_points : int
        The outline points that drive the warp.
    grid : int
        The spacing (pixels) at which the spline is evaluated before the warp maps are
        interpolated to full size.
    smoothing : float
        Relaxes the spline so that unlike outlines do not fold it.
    """

    def __init__(
        self,
        a: np.ndarray,
        b: np.ndarray,
        *,
        n_points: int = 64,
        grid: int = 4,
        smoothing: float = 1.0,
    ) -> None:
        _check_pair(a, b)
        self.a, self.b = a, b
        self.grid, self.smoothing = max(1, int(grid)), float(smoothing)
        self.points_a, self.points_b = _matched_outlines(a, b, n_points)

    @property
    def matched(self) -> bool:
        """Whether outlines were found (otherwise ``at`` is a plain dissolve)."""
        return self.points_a is not None

    def at(self, t: float) -> np.ndarray:
        """The in-between at ``t`` in [0, 1] (0 gives ``a``, 1 gives ``b``)."""
        t = float(np.clip(t, 0.0, 1.0))
        if t == 0.0:
            return self.a.copy()
        if t == 1.0:
            return self.b.copy()
        if self.points_a is None or self.points_b is None:
            return cross_dissolve(self.a, self.b, t)
        middle = (1 - t) * self.points_a + t * self.points_b
        warped_a = self._warp(self.a, middle, self.points_a)
        warped_b = self._warp(self.b, middle, self.points_b)
        return cross_dissolve(warped_a, warped_b, t)

    def _warp(self, image: np.ndarray, target_xy: np.ndarray, source_xy: np.ndarray) -> np.ndarray:
        """Warp ``image`` so that its ``source_xy`` points land on ``target_xy``."""
        from scipy.interpolate import RBFInterpolator  # 0.6 s to import: only when morphing

        h, w = image.shape[:2]
        border = _border_points(w, h)
        spline = RBFInterpolator(
            np.vstack([target_xy, border]),
            np.vstack([source_xy, border]),
            kernel="thin_plate_spline",
            smoothing=self.smoothing,
        )
        gx = np.arange(0, w + self.grid, self.grid, dtype=np.float64)
        gy = np.arange(0, h + self.grid, self.grid, dtype=np.float64)
        xx, yy = np.meshgrid(gx, gy)
        source = spline(np.column_stack([xx.ravel(), yy.ravel()])).reshape(len(gy), len(gx), 2)
        # interpolate the coarse maps to every pixel: pixel (x, y) sits at x / grid cells
        scale = np.array([[1.0 / self.grid, 0, 0], [0, 1.0 / self.grid, 0]])
        maps = [
            cv2.warpAffine(
                source[..., k].astype(np.float32),
                scale,
                (w, h),
                flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                borderMode=cv2.BORDER_REPLICATE,
            )
            for k in range(2)
        ]
        premultiplied = _premultiply(image)
        warped = cv2.remap(
            premultiplied, maps[0], maps[1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT
        )
        return _unpremultiply(warped)


def _matched_outlines(
    a: np.ndarray, b: np.ndarray, n_points: int
) -> tuple[np.ndarray, np.ndarray] | tuple[None, None]:
    """Evenly resampled outlines of both alphas, aligned; (None, None) if either has none."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a stray blob in a sprite does not matter here
            pa = sample_contour(a[..., 3] > 127, n_points).points_xy
            pb = sample_contour(b[..., 3] > 127, n_points).points_xy
    except MaskError:
        return None, None
    return pa, align_cyclic(pa, pb)


def _border_points(w: int, h: int, per_side: int = 4) -> np.ndarray:
    """Fixed points along the canvas border that keep the warp from drifting there."""
    xs = np.linspace(0, w - 1, per_side + 1)
    ys = np.linspace(0, h - 1, per_side + 1)
    top = np.column_stack([xs, np.zeros_like(xs)])
    bottom = np.column_stack([xs, np.full_like(xs, h - 1)])
    left = np.column_stack([np.zeros_like(ys[1:-1]), ys[1:-1]])
    right = np.column_stack([np.full_like(ys[1:-1], w - 1), ys[1:-1]])
    return np.vstack([top, bottom, left, right])


def _premultiply(rgba: np.ndarray) -> np.ndarray:
    f = rgba.astype(np.float32) / 255.0
    f[..., :3] *= f[..., 3:]
    return f


def _unpremultiply(f: np.ndarray) -> np.ndarray:
    alpha = f[..., 3:]
    color = np.divide(f[..., :3], alpha, out=np.zeros_like(f[..., :3]), where=alpha > 1e-6)
    out = np.concatenate([color, alpha], axis=2)
    return np.round(np.clip(out, 0, 1) * 255).astype(np.uint8)


def inbetween(
    a: np.ndarray, b: np.ndarray, t: float, *, method: MorphMethod = "dissolve"
) -> np.ndarray:
    """One in-between of two sprites by ``"dissolve"`` or ``"morph"``.

    Set up each call; keep a ``Morph`` to evaluate many t for one pair.

    Parameters
    ----------
    a, b : (H, W, 4) uint8 ndarray
    t : float
        In [0, 1].
    method : {"dissolve", "morph"}

    Returns
    -------
    (H, W, 4) uint8 ndarray

    Raises
    ------
    HerdstudioError
        For another method.
    """
    if method == "dissolve":
        return cross_dissolve(a, b, t)
    if method == "morph":
        return Morph(a, b).at(t)
    raise HerdstudioError(f"unknown in-between method {method!r}; use 'dissolve' or 'morph'")

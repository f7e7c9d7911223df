"""Rasterising a projected skeleton (one filled ellipse per bone) and IoU (Eq. 6).

Ellipses are drawn as 16-gons with ``cv2.fillConvexPoly`` at 1/16-pixel precision: a
skeleton of 40 bones on a 160-pixel canvas renders in about 50 microseconds, which is
what makes a few thousand IoU evaluations per fit affordable. ``WorkingCanvas`` holds
a silhouette cropped and scaled to that working resolution.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from herdstudio.core.errors import MaskError
from herdstudio.core.pose.kinematics import Placement, Pose, ViewAxis, skeleton_2d
from herdstudio.core.pose.outline import bone_ellipses
from herdstudio.core.pose.skeleton import Template

N_VERTICES = 16
SHIFT = 4  # fixed-point bits of the vertex coordinates given to OpenCV
_PHI = np.linspace(0.0, 2.0 * math.pi, N_VERTICES, endpoint=False)
# inflate the inscribed 16-gon so that its area equals the ellipse's
_AREA_FIX = math.sqrt(2 * math.pi / (N_VERTICES * math.sin(2 * math.pi / N_VERTICES)))
UNIT_CIRCLE = _AREA_FIX * np.stack([np.cos(_PHI), np.sin(_PHI)], axis=1)


def ellipse_polygons(centres: np.ndarray, axes: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Polygon vertices of N ellipses given by centre, half-axes and angle.

    Parameters
    ----------
    centres : (N, 2) float ndarray
        Ellipse centres.
    axes : (N, 2) float ndarray
        (half-length, half-width) of each.
    angles : (N,) float ndarray
        Rotation of the long axis, radians.

    Returns
    -------
    (N, 16, 2) float ndarray
        16 vertices per ellipse.
    """
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    a = axes[:, 0:1] * UNIT_CIRCLE[None, :, 0]
    b = axes[:, 1:2] * UNIT_CIRCLE[None, :, 1]
    x = centres[:, 0:1] + a * c - b * s
    y = centres[:, 1:2] + a * s + b * c
    return np.stack([x, y], axis=2)


def inset(polygons: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Ellipse polygons (pixels) pulled in by half a pixel towards their centres.

    ``cv2.fillConvexPoly`` also sets the pixels its outline crosses, which fattens every bone
    by about half a pixel each side (a third of a thin leg on a small canvas); the inset makes
    the drawn area match the ellipse's.

    Parameters
    ----------
    polygons : (N, K, 2) float ndarray
        Vertices in pixels.
    radii : (N, K) float ndarray
        The vertices' distances from their centres, in pixels.

    Returns
    -------
    (N, K, 2) float ndarray
    """
    centres = polygons.mean(axis=1, keepdims=True)
    factor = np.clip(1.0 - 0.5 / np.maximum(radii, 1e-9), 0.0, 1.0)
    return centres + (polygons - centres) * factor[..., None]


def draw_polygons(canvas: np.ndarray, polygons: np.ndarray) -> None:
    """Fill each convex ellipse polygon into a uint8 canvas (in place, value 255).

    Parameters
    ----------
    canvas : (H, W) uint8 ndarray
        Drawn into.
    polygons : (N, K, 2) float ndarray
        Pixel coordinates (sub-pixel precision is kept).
    """
    centres = polygons.mean(axis=1, keepdims=True)
    polygons = inset(polygons, np.linalg.norm(polygons - centres, axis=2))
    fixed = np.rint(polygons * (1 << SHIFT)).astype(np.int32)
    for poly in fixed:
        cv2.fillConvexPoly(canvas, poly, 255, cv2.LINE_8, SHIFT)


def skeleton_polygons(template: Template, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Model-2D ellipse polygons of the drawn bones, and the joint index of each.

    Parameters
    ----------
    template : Template
    uv : (J, 2) float ndarray
        The joints projected to the view's picture plane.

    Returns
    -------
    polygons : (B, 16, 2) float ndarray
        One per bone of non-zero width.
    joints : (B,) int ndarray
        The joint each bone ends at.
    """
    centres, axes, angles = bone_ellipses(template, uv)
    drawn = np.flatnonzero(axes[:, 1] > 0)
    return ellipse_polygons(centres[drawn], axes[drawn], angles[drawn]), drawn


def render_skeleton(
    template: Template,
    pose: Pose | None,
    axis: ViewAxis,
    placement: Placement,
    shape: tuple[int, int],
) -> np.ndarray:
    """The skeleton drawn as filled bone ellipses: a bool mask of ``shape`` (H, W).

    Parameters
    ----------
    template : Template
    pose : Pose or None
        None draws the rest pose.
    axis : ViewAxis
        The view's axis.
    placement : Placement
        Model-2D to pixel mapping.
    shape : (int, int)
        (H, W) of the mask.

    Returns
    -------
    (H, W) bool ndarray
    """
    polygons, _ = skeleton_polygons(template, skeleton_2d(template, pose, axis))
    canvas = np.zeros(shape, np.uint8)
    draw_polygons(canvas, placement.apply(polygons))
    return canvas > 0


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two masks of one shape (Eq. 6); 0 if both are empty.

    Parameters
    ----------
    a, b : (H, W) bool ndarray

    Returns
    -------
    float
        In [0, 1].

    Examples
    --------
    >>> a = np.zeros((2, 4), bool); a[:, :2] = True
    >>> iou(a, np.ones((2, 4), bool))
    0.5
    """
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    union = np.count_nonzero(a | b)
    return float(np.count_nonzero(a & b) / union) if union else 0.0


FIT_SIDE = 224
"""The working canvas's longer side, in pixels, while a fit searches (``fitting.fit_pose``)."""


@dataclass(frozen=True, eq=False)
class WorkingCanvas:
    """A silhouette cropped around its bounding box (plus a margin) and scaled down.

    A canvas point p maps to the mask pixel ``p / factor + origin``.

    Attributes
    ----------
    target : (S, S) uint8 ndarray
        The scaled silhouette, 0/255.
    origin : (float, float)
        The crop's top-left corner in mask pixels.
    factor : float
        Canvas pixels per mask pixel.
    area : int
        The number of set pixels of ``target``.
    coverage : (S, S) uint8 ndarray or None
        The share (0-255) of each canvas pixel the mask covers, for the fit's anti-aliased
        (smooth) IoU.
    """

    target: np.ndarray
    origin: tuple[float, float]
    factor: float
    area: int
    coverage: np.ndarray | None = None

    @classmethod
    def from_mask(
        cls, mask: np.ndarray, *, side: int = FIT_SIDE, margin: float = 0.15
    ) -> WorkingCanvas:
        """Crop ``mask`` to its bbox grown by ``margin`` on each side; scale the longer side.

        Parameters
        ----------
        mask : (H, W) bool array_like
        side : int
            The canvas's side in pixels; a smaller crop is not scaled up.
        margin : float
            Share of the bbox's longer side added on each side; the crop is square.

        Returns
        -------
        WorkingCanvas

        Raises
        ------
        MaskError
            A mask that is not 2-D, is empty, or vanishes when scaled down.
        """
        mask = np.asarray(mask, bool)
        if mask.ndim != 2:
            raise MaskError(f"a mask must be a 2-D image, not shape {mask.shape}")
        ys, xs = np.nonzero(mask)
        if xs.size == 0:
            raise MaskError("the mask is empty: it has no foreground pixel to fit to")
        x0, x1, y0, y1 = int(xs.min()), int(xs.max()) + 1, int(ys.min()), int(ys.max()) + 1
        size = max(x1 - x0, y1 - y0)
        box = int(math.ceil(size * (1 + 2 * margin)))
        bx0 = (x0 + x1 - box) // 2
        by0 = (y0 + y1 - box) // 2
        crop = np.zeros((box, box), np.float32)
        sx0, sy0 = max(bx0, 0), max(by0, 0)
        sx1, sy1 = min(bx0 + box, mask.shape[1]), min(by0 + box, mask.shape[0])
        crop[sy0 - by0 : sy1 - by0, sx0 - bx0 : sx1 - bx0] = mask[sy0:sy1, sx0:sx1]
        side = min(side, box)
        factor = side / box
        scaled = cv2.resize(crop, (side, side), interpolation=cv2.INTER_AREA)
        # cv2.resize maps canvas pixel centre c to crop coordinate (c + 0.5) / factor - 0.5
        origin = (bx0 + 0.5 / factor - 0.5, by0 + 0.5 / factor - 0.5)
        target = np.where(scaled >= 0.5, 255, 0).astype(np.uint8)
        area = int(cv2.countNonZero(target))
        if area == 0:
            raise MaskError("the mask is too small to fit a skeleton to")
        coverage = np.rint(np.clip(scaled, 0, 1) * 255).astype(np.uint8)
        return cls(target, origin, factor, area, coverage)

    def to_canvas(self, placement: Placement) -> Placement:
        """A placement in mask pixels expressed on this canvas.

        Parameters
        ----------
        placement : Placement

        Returns
        -------
        Placement
            The inverse of ``to_mask``.
        """
        return Placement(
            (placement.tx - self.origin[0]) * self.factor,
            (placement.ty - self.origin[1]) * self.factor,
            placement.scale * self.factor,
            placement.flip,
        )

    def to_mask(self, placement: Placement) -> Placement:
        """A placement on this canvas expressed in mask pixels.

        Parameters
        ----------
        placement : Placement

        Returns
        -------
        Placement
            The inverse of ``to_canvas``.
        """
        return Placement(
            placement.tx / self.factor + self.origin[0],
            placement.ty / self.factor + self.origin[1],
            placement.scale / self.factor,
            placement.flip,
        )

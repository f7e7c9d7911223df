"""The drawn skeleton's outline (one ellipse per bone) and a first placement over a silhouette."""

from __future__ import annotations

import math

import numpy as np

from herdstudio.core.errors import FitError
from herdstudio.core.pose.kinematics import Placement, Pose, skeleton_2d
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.project.model import ViewAxis


def bone_ellipses(template: Template, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centres (J, 2), half-axes (J, 2) and angles (J,) of the projected bone ellipses.

    Each bone is a spheroid (its length by its width) seen along the axis: the outline
    is an ellipse across the bone of the template width and, along the projected bone,
    of the projected length when the bone lies in the picture plane, never shorter than
    the width for a bone at least as long as it is wide (seen end-on a bone is a disc, not
    a line). Row 0 (the root) is unused.

    Parameters
    ----------
    template : Template
        The skeleton (bone lengths and widths).
    uv : (J, 2) float ndarray
        Model-2D joint positions (``kinematics.skeleton_2d``).

    Returns
    -------
    centres : (J, 2) float64 ndarray
    axes : (J, 2) float64 ndarray
        Half-axes along and across each bone.
    angles : (J,) float64 ndarray
        Radians, of each bone in the picture plane.
    """
    parents = template.parents
    start = uv[np.maximum(parents, 0)]
    vectors = uv - start
    projected = np.linalg.norm(vectors, axis=1)
    lengths = np.linalg.norm(template.offsets, axis=1)
    half_width = 0.5 * template.widths
    along = _spheroid_half_length(projected, lengths, half_width)
    angles = np.arctan2(vectors[:, 1], vectors[:, 0])
    centres = 0.5 * (uv + start)
    axes = np.stack([along, half_width], axis=1)
    axes[parents < 0] = 0.0
    return centres, axes, angles


def _spheroid_half_length(projected: np.ndarray, lengths: np.ndarray, half_width: np.ndarray):
    ratio = np.divide(projected, lengths, out=np.zeros_like(projected), where=lengths > 0)
    return np.sqrt((0.5 * projected) ** 2 + half_width**2 * np.clip(1 - ratio**2, 0, 1))


def initial_placement(
    mask: np.ndarray,
    template: Template,
    axis: ViewAxis,
    *,
    flip: bool = False,
    pose: Pose | None = None,
) -> Placement:
    """A first placement of the (rest) skeleton over a silhouette, from bbox and moments.

    The scale matches the geometric mean of the bounding-box ratios (width and height);
    the translation puts the skeleton's area centroid on the silhouette's centroid.

    Parameters
    ----------
    mask : (H, W) bool ndarray
        The silhouette.
    template : Template
        The skeleton.
    axis : {"side", "top", "front"} or (x, y, z)
        The view axis.
    flip : bool
        The animal faces left.
    pose : dict of str to (w, x, y, z), optional
        The pose to place (the rest pose when None).

    Returns
    -------
    kinematics.Placement
        In the mask's pixels.

    Raises
    ------
    FitError
        An empty silhouette, or a template that draws nothing.
    """
    ys, xs = np.nonzero(mask)
    if xs.size == 0:
        raise FitError("the silhouette is empty: nothing to fit")
    uv = skeleton_2d(template, pose, axis)
    centres, axes, angles = bone_ellipses(template, uv)
    drawn = axes[:, 1] > 0
    if not drawn.any():
        raise FitError(f"template {template.name!r} draws nothing (all bone widths are 0)")
    centres, axes, angles = centres[drawn], axes[drawn], angles[drawn]
    ext_u = np.hypot(axes[:, 0] * np.cos(angles), axes[:, 1] * np.sin(angles))
    ext_v = np.hypot(axes[:, 0] * np.sin(angles), axes[:, 1] * np.cos(angles))
    width = np.max(centres[:, 0] + ext_u) - np.min(centres[:, 0] - ext_u)
    height = np.max(centres[:, 1] + ext_v) - np.min(centres[:, 1] - ext_v)
    sil_w, sil_h = float(xs.max() - xs.min() + 1), float(ys.max() - ys.min() + 1)
    scale = math.sqrt(sil_w / max(width, 1e-9) * sil_h / max(height, 1e-9))
    areas = axes[:, 0] * axes[:, 1]
    centroid = (centres * areas[:, None]).sum(0) / areas.sum()
    f = -1.0 if flip else 1.0
    tx = float(xs.mean()) - f * scale * centroid[0]
    ty = float(ys.mean()) + scale * centroid[1]
    return Placement(tx, ty, scale, flip)

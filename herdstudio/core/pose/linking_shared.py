"""What two views both see, for the shared link: a direction and each bone's position along it.

Two orthographic views with axes a1 and a2 both see positions along ``d = a1 x a2``
(``shared_direction``: side and top, the forward axis x; side and front, the vertical y).
Two level cameras share only the vertical, and in a legged gait the vertical holds little
of the motion: the feet's lift and the body's bob, a few per cent of a body length, which
the fits' placement errors swamp. Both also see the body's forward axis x, foreshortened
by ``|right . x|`` (known from the axes), and along it the limbs make the stride, the
same instant in both views; the lateral axis z leaks into that reading, but a limb's z
barely moves over a cycle and goes with the mean the link takes out. So two level views
that both see x at least ``STRIDE_SEEN`` of its length compare along x
(``compared_direction``); every other pair along d.

Along a direction c, a view reads a point's picture-plane position (u, v) as
``(u, v) . (c . right, c . up) / |(c . right, c . up)|^2``: the position itself when c is in
the picture plane, and its estimate from the foreshortened picture when c leans out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from herdstudio.core.errors import LinkError
from herdstudio.core.pose.kinematics import Placement, Pose, forward_kinematics, skeleton_2d
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.pose.view_axes import view_axis_vector, view_basis
from herdstudio.core.project.model import ViewAxis

PARALLEL_DEGREES = 20.0
STRIDE_SEEN = 0.3  # the least share of the forward axis each level view must see
MAX_PIXELS = 20000  # silhouette pixels read per frame (evenly subsampled beyond)
_FORWARD = np.array([1.0, 0.0, 0.0])


def shared_direction(
    axis_a: ViewAxis, axis_b: ViewAxis, *, parallel_degrees: float = PARALLEL_DEGREES
) -> np.ndarray | None:
    """The unit direction ``a1 x a2`` both views see, or None for (nearly) parallel axes.

    Parameters
    ----------
    axis_a, axis_b : {"side", "top", "front"} or (x, y, z)
        The two views' axes.
    parallel_degrees : float
        Axes closer than this share no direction.

    Returns
    -------
    (3,) float64 ndarray or None
        Unit length.
    """
    cross = np.cross(view_axis_vector(axis_a), view_axis_vector(axis_b))
    norm = float(np.linalg.norm(cross))
    if norm < math.sin(math.radians(parallel_degrees)):
        return None
    return cross / norm


def compared_direction(
    axis_a: ViewAxis, axis_b: ViewAxis, *, parallel_degrees: float = PARALLEL_DEGREES
) -> np.ndarray | None:
    """The direction the shared link compares along (module doc); None for parallel axes.

    Parameters
    ----------
    axis_a, axis_b, parallel_degrees
        As for ``shared_direction``.

    Returns
    -------
    (3,) float64 ndarray or None
        The forward axis x for two level views that both see it, else ``a1 x a2``.
    """
    shared = shared_direction(axis_a, axis_b, parallel_degrees=parallel_degrees)
    if shared is None:
        return None
    level = abs(float(shared[1])) > math.cos(math.radians(parallel_degrees))
    if level and min(seen_share(axis, _FORWARD) for axis in (axis_a, axis_b)) >= STRIDE_SEEN:
        return _FORWARD.copy()
    return shared


def seen_share(axis: ViewAxis, direction: np.ndarray) -> float:
    """How much of a unit ``direction`` the view's picture plane shows (1: all of it).

    Parameters
    ----------
    axis : {"side", "top", "front"} or (x, y, z)
        The view axis.
    direction : (3,) float ndarray
        A unit model direction.

    Returns
    -------
    float
        The length of its projection on the picture plane, in [0, 1].
    """
    return float(np.linalg.norm(_in_plane(axis, direction)))


def body_length(template: Template) -> float:
    """The largest extent of the rest skeleton along x, y or z (the unit of observables).

    Parameters
    ----------
    template : Template
        The skeleton.

    Returns
    -------
    float
        Template units; 1.0 for a skeleton of no extent.
    """
    rest = forward_kinematics(template)
    extent = float(np.max(rest.max(axis=0) - rest.min(axis=0)))
    return extent if extent > 1e-9 else 1.0


def observables(
    template: Template,
    poses: Sequence[Pose],
    direction: np.ndarray,
    joints: Sequence[str],
    axis: ViewAxis,
) -> np.ndarray:
    """(N, J) positions of ``joints`` along ``direction`` as the view reads them.

    Parameters
    ----------
    template : Template
        The skeleton.
    poses : sequence of dict of str to (w, x, y, z)
        The fitted poses, one per frame.
    direction : (3,) float ndarray
        Unit model direction (read from the picture as the module doc says).
    joints : sequence of str
        The joints to read.
    axis : {"side", "top", "front"} or (x, y, z)
        The view axis.

    Returns
    -------
    (N, J) float64 ndarray
        Relative to the root, in body lengths (``body_length``).

    Raises
    ------
    LinkError
        The view does not see ``direction``.
    """
    index = [template.index(name) for name in joints]
    reading = _reading(axis, direction)
    scale = body_length(template)
    rows = []
    for pose in poses:
        uv = skeleton_2d(template, pose, axis)
        rows.append((uv[index] - uv[0]) @ reading / scale)
    return np.array(rows, float).reshape(len(rows), len(index))


def bone_observables(
    template: Template,
    pose: Pose,
    placement: Placement,
    mask: np.ndarray,
    axis: ViewAxis,
    direction: np.ndarray,
    bones: Sequence[int],
) -> np.ndarray:
    """Per bone: the mean position along ``direction`` of the silhouette pixels it covers.

    Each pixel of ``mask`` goes to the nearest fitted bone ``bones[k]`` (joint indices;
    distance to the bone's segment less half its width), relative to the root, in body
    lengths, read as the module doc says. A bone the fit turned the wrong way (to stand in
    for foreshortening) still gets the pixels of the limb it explains, and their position
    is what both views see. A bone with fewer than three pixels gets its fitted midpoint.

    Parameters
    ----------
    template, pose : Template, dict of str to (w, x, y, z)
        The fitted skeleton.
    placement : Placement
        The fit's placement on ``mask``.
    mask : (H, W) bool ndarray
        The silhouette.
    axis : {"side", "top", "front"} or (x, y, z)
        The view axis.
    direction : (3,) float ndarray
        Unit model direction to read along.
    bones : sequence of int
        Joint indices of the bones' ends.

    Returns
    -------
    (B,) float64 ndarray
        Body lengths.

    Raises
    ------
    LinkError
        The view does not see ``direction``.
    """
    d = _reading(axis, direction)
    rows, cols = np.nonzero(mask)
    step = max(1, len(rows) // MAX_PIXELS)
    rows, cols = rows[::step], cols[::step]
    facing = -1.0 if placement.flip else 1.0
    pixels = np.stack(
        [facing * (cols - placement.tx) / placement.scale, (placement.ty - rows) / placement.scale],
        axis=1,
    )
    uv = skeleton_2d(template, pose, axis)
    bones = np.asarray(bones, int)
    start, end = uv[template.parents[bones]], uv[bones]
    along = end - start
    share = ((pixels[:, None] - start[None]) * along[None]).sum(axis=2)
    share = np.clip(share / np.maximum((along**2).sum(axis=1), 1e-12)[None], 0.0, 1.0)
    nearest = start[None] + share[..., None] * along[None]
    gap = np.linalg.norm(pixels[:, None] - nearest, axis=2) - 0.5 * template.widths[bones][None]
    owner = np.argmin(gap, axis=1) if len(pixels) else np.zeros(0, int)
    coordinate = pixels @ d
    out = 0.5 * (start + end) @ d
    counts = np.bincount(owner, minlength=len(bones))
    sums = np.bincount(owner, weights=coordinate, minlength=len(bones))
    covered = counts >= 3
    out[covered] = sums[covered] / counts[covered]
    return out / body_length(template)


def _in_plane(axis: ViewAxis, direction: np.ndarray) -> np.ndarray:
    """``(d . right, d . up)`` of the view along ``axis``."""
    basis = view_basis(axis)
    d = np.asarray(direction, float)
    return np.array([float(d @ basis.right), float(d @ basis.up)])


def _reading(axis: ViewAxis, direction: np.ndarray) -> np.ndarray:
    """The picture-plane vector whose dot with (u, v) reads a position along ``direction``."""
    d = _in_plane(axis, direction)
    share = float(d @ d)
    if share < 1e-6:
        raise LinkError(f"the view along {axis} does not see the direction {direction}")
    return d / share

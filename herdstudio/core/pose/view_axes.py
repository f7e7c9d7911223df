"""View axes and their picture planes: named or custom axes, angles about the vertical.

The view axis points from the animal towards the camera; the picture plane has ``right``
and ``up`` vectors with ``up = axis x right`` (so a positive rotation about the axis is
counter-clockwise on screen). For a custom axis ``right = up x axis``; if the axis is
(nearly) vertical, right is +x projected on the plane. Model-2D coordinates are
(u, v) = (p . right, p . up), v up. A module of its own because the CLI, the GUI, the
in-plane limits and the exports read view axes without any skeleton:

=======  ===========  ==========  ==========================================
view     axis         right       up
=======  ===========  ==========  ==========================================
side     +z           +x          +y   (the animal faces right)
top      +y           +x          -z   (seen from above, head to the right)
front    +x           -z          +y   (seen from in front)
custom   a            see above   the world up (+y) projected on the plane
=======  ===========  ==========  ==========================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from herdstudio.core.errors import FitError
from herdstudio.core.project.model import NAMED_AXES, ViewAxis

NAMED_VECTORS = {"side": (0.0, 0.0, 1.0), "top": (0.0, 1.0, 0.0), "front": (1.0, 0.0, 0.0)}


@dataclass(frozen=True, eq=False)
class ViewBasis:
    """The picture plane of a view axis: ``axis`` points to the camera.

    Attributes
    ----------
    axis, right, up : (3,) float ndarray
        Orthonormal, ``up = axis x right`` (see the module table).
    """

    axis: np.ndarray
    right: np.ndarray
    up: np.ndarray

    def project(self, points: np.ndarray) -> np.ndarray:
        """Orthographic projection of (..., 3) model points to (..., 2) (u right, v up).

        Parameters
        ----------
        points : (..., 3) float array_like

        Returns
        -------
        (..., 2) float ndarray
            (p . right, p . up).
        """
        points = np.asarray(points, float)
        return np.stack([points @ self.right, points @ self.up], axis=-1)


def view_axis_vector(axis: ViewAxis) -> np.ndarray:
    """The unit view axis of ``"side"``, ``"top"``, ``"front"`` or a 3-vector.

    Parameters
    ----------
    axis : {"side", "top", "front"} or (x, y, z)
        The direction from the animal to the camera, in model coordinates: x the animal's
        forward (its head), y up, z towards the side camera.

    Returns
    -------
    (3,) float64 ndarray
        Unit length.

    Raises
    ------
    FitError
        An unknown name, not three numbers, or a vector that is not finite or has length 0.

    Examples
    --------
    >>> view_axis_vector("top"), view_axis_vector((0, 0, 2))
    (array([0., 1., 0.]), array([0., 0., 1.]))
    """
    if isinstance(axis, str):
        if axis not in NAMED_VECTORS:
            raise FitError(
                f"unknown view {axis!r}: use one of {', '.join(NAMED_AXES)} or a 3-vector x,y,z"
            )
        return np.array(NAMED_VECTORS[axis])
    try:
        vector = np.asarray(axis, float).reshape(3)
    except (TypeError, ValueError):
        raise FitError(f"a view axis must be 3 numbers, not {axis!r}") from None
    norm = float(np.linalg.norm(vector))
    if not math.isfinite(norm) or norm < 1e-9:
        shown = ", ".join(f"{c:g}" for c in vector)
        raise FitError(f"the view axis ({shown}) has length 0: give a direction")
    return vector / norm


def axis_about_vertical(degrees: float) -> tuple[float, float, float]:
    """The horizontal view axis turned ``degrees`` about the vertical from the side view.

    0 is ``side`` (+z), 90 ``front`` (+x), -90 the rear (-x), 180 the other side: a
    three-quarter view from the front is about 45, one from behind about -45.

    Parameters
    ----------
    degrees : float

    Returns
    -------
    (x, y, z) tuple of float
        Unit length, y = 0; components rounded to 12 decimals.

    Raises
    ------
    FitError
        ``degrees`` is not finite.

    Examples
    --------
    >>> axis_about_vertical(90), axis_about_vertical(180)
    ((1.0, 0.0, 0.0), (0.0, 0.0, -1.0))
    """
    if not math.isfinite(degrees):
        raise FitError(f"a view angle must be a finite number of degrees, not {degrees}")
    t = math.radians(degrees)
    return (round(math.sin(t), 12) + 0.0, 0.0, round(math.cos(t), 12) + 0.0)


def axis_degrees(axis: ViewAxis) -> float | None:
    """The angle about the vertical of a (nearly) horizontal axis (see above), else None.

    Parameters
    ----------
    axis : {"side", "top", "front"} or (x, y, z)

    Returns
    -------
    float or None
        Degrees in [-180, 180], the inverse of ``axis_about_vertical``; None when the unit
        axis has ``|y| > 1e-6``.

    Raises
    ------
    FitError
        As for ``view_axis_vector``.
    """
    a = view_axis_vector(axis)
    if abs(a[1]) > 1e-6:
        return None
    return math.degrees(math.atan2(float(a[0]), float(a[2])))


def view_basis(axis: ViewAxis) -> ViewBasis:
    """The picture plane (right, up) of a view axis (see the module table).

    Parameters
    ----------
    axis : {"side", "top", "front"} or (x, y, z)

    Returns
    -------
    ViewBasis

    Raises
    ------
    FitError
        As for ``view_axis_vector``.
    """
    a = view_axis_vector(axis)
    world_up = np.array([0.0, 1.0, 0.0]) - a[1] * a
    if np.linalg.norm(world_up) > 1e-6:
        up = world_up / np.linalg.norm(world_up)
        right = np.cross(up, a)
    else:
        forward = np.array([1.0, 0.0, 0.0]) - a[0] * a
        right = forward / np.linalg.norm(forward)
        up = np.cross(a, right)
    return ViewBasis(a, right, up)

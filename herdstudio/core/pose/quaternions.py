"""Unit quaternions (w, x, y, z): products, axis-angle, normalising, matrices, twist, slerp.

A joint's local rotation is a unit quaternion (w, x, y, z), and a product ``a * b`` applies
b first, then a. These helpers work on plain arrays and know nothing of templates or view
axes, so they live apart from ``kinematics``: linking, composing two views, the tilt
search and the BVH export use them directly.
"""

from __future__ import annotations

import math

import numpy as np


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b (apply b, then a); works on (..., 4) arrays.

    Parameters
    ----------
    a, b : (..., 4) float array_like
        Quaternions (w, x, y, z); the leading shapes broadcast.

    Returns
    -------
    (..., 4) float ndarray
        Not normalized (a product of unit quaternions is unit up to rounding).

    Examples
    --------
    >>> quarter = quat_about(np.array([0.0, 0.0, 1.0]), np.pi / 2)  # 90 degrees about z
    >>> np.round(quat_multiply(quarter, quarter), 6) + 0.0  # 180 degrees about z
    array([0., 0., 0., 1.])
    """
    aw, ax, ay, az = np.moveaxis(np.asarray(a, float), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, float), -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def quat_about(axis: np.ndarray, angle: float) -> np.ndarray:
    """The unit quaternion turning by ``angle`` radians about the unit vector ``axis``.

    Parameters
    ----------
    axis : (3,) float array_like
        Unit length (not normalized here).
    angle : float
        Radians, right-handed (counter-clockwise seen from the tip of ``axis``).

    Returns
    -------
    (4,) float ndarray
        (w, x, y, z).

    Examples
    --------
    >>> np.round(quat_about(np.array([0.0, 1.0, 0.0]), np.pi), 6) + 0.0
    array([0., 0., 1., 0.])
    """
    half = 0.5 * angle
    return np.concatenate([[math.cos(half)], math.sin(half) * np.asarray(axis, float)])


def quat_normalize(q: np.ndarray) -> np.ndarray:
    """q scaled to unit length; ValueError for a zero or non-finite quaternion.

    Parameters
    ----------
    q : (4,) float array_like
        (w, x, y, z), any length.

    Returns
    -------
    (4,) float ndarray

    Raises
    ------
    ValueError
        The norm is below 1e-12 or not finite.
    """
    q = np.asarray(q, float)
    norm = float(np.linalg.norm(q))
    if not math.isfinite(norm) or norm < 1e-12:
        raise ValueError(f"not a rotation quaternion: {q.tolist()}")
    return q / norm


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """The 3x3 rotation matrix of a unit quaternion.

    Parameters
    ----------
    q : (4,) float array_like
        (w, x, y, z); normalized first.

    Returns
    -------
    (3, 3) float ndarray
        Acts on column vectors: ``quat_to_matrix(q) @ v``.

    Raises
    ------
    ValueError
        As for ``quat_normalize``.
    """
    w, x, y, z = quat_normalize(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def twist_angle(q: np.ndarray, axis: np.ndarray) -> float:
    """Angle (radians, in [-pi, pi]) of the twist of q about ``axis`` (swing-twist split).

    Parameters
    ----------
    q : (4,) float array_like
        A unit quaternion (w, x, y, z).
    axis : (3,) float array_like
        Unit length.

    Returns
    -------
    float

    Examples
    --------
    >>> z = np.array([0.0, 0.0, 1.0])
    >>> round(twist_angle(quat_about(z, 0.5), z), 6), round(twist_angle(quat_about(z, 0.5), -z), 6)
    (0.5, -0.5)
    """
    w, *v = np.asarray(q, float)
    angle = 2.0 * math.atan2(float(np.dot(v, axis)), w)
    return math.remainder(angle, 2 * math.pi)


def slerp(a: np.ndarray, b: np.ndarray, t: float) -> np.ndarray:
    """Spherical interpolation from a (t=0) to b (t=1) along the shorter arc.

    Parameters
    ----------
    a, b : (4,) float array_like
        Quaternions (w, x, y, z); normalized first.
    t : float
        Share of the way from a to b.

    Returns
    -------
    (4,) float ndarray
        Unit length; b's sign may be flipped to take the shorter arc.

    Raises
    ------
    ValueError
        As for ``quat_normalize``.
    """
    a, b = quat_normalize(a), quat_normalize(b)
    dot = float(np.dot(a, b))
    if dot < 0:
        b, dot = -b, -dot
    if dot > 0.9995:
        return quat_normalize(a + t * (b - a))
    theta = math.acos(dot)
    return (math.sin((1 - t) * theta) * a + math.sin(t * theta) * b) / math.sin(theta)

"""Quaternions, forward kinematics, projection along a view axis, and the 2-D placement.

Conventions: quaternions are (w, x, y, z), unit length; a joint's local rotation turns
the bones below it (see ``skeleton``). The view axis points from the animal towards the
camera; the picture plane has ``right`` and ``up`` vectors with ``up = axis x right``
(so a positive rotation about the axis is counter-clockwise on screen):

=======  ===========  ==========  ==========================================
view     axis         right       up
=======  ===========  ==========  ==========================================
side     +z           +x          +y   (the animal faces right)
top      +y           +x          -z   (seen from above, head to the right)
front    +x           -z          +y   (seen from in front)
custom   a            see below   the world up (+y) projected on the plane
=======  ===========  ==========  ==========================================

For a custom axis ``right = up x axis``; if the axis is (nearly) vertical, right is +x
projected on the plane. Model-2D coordinates are (u, v) = (p . right, p . up), v up; a
``Placement`` maps them to image pixels (x right, y down, pixel centres at integers).

In-plane poses (``PlanarChain``): every fitted rotation is a rotation about the view axis
expressed in the parent joint's frame (the parent's global rotation applied to the axis'
inverse). All global rotations are then rotations about the one view axis, so they
commute and the projection of the 3-D forward kinematics is exactly a planar chain whose
bone vectors are the projected rest offsets turned by the summed angles -- the same for
every view axis, and starting from any base pose, not only the rest pose.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from herdstudio.core.errors import FitError
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.project.model import NAMED_AXES, ViewAxis

Pose = Mapping[str, tuple[float, float, float, float]]
IDENTITY = (1.0, 0.0, 0.0, 0.0)
NAMED_VECTORS = {"side": (0.0, 0.0, 1.0), "top": (0.0, 1.0, 0.0), "front": (1.0, 0.0, 0.0)}


# --- quaternions --------------------------------------------------------------------------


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


# --- view axis and projection ---------------------------------------------------------------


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


# --- forward kinematics ---------------------------------------------------------------------


def pose_array(template: Template, pose: Pose | None) -> np.ndarray:
    """(J, 4) unit quaternions in template order; joints missing from ``pose`` are at rest.

    Parameters
    ----------
    template : Template
    pose : dict of str to (w, x, y, z) or None
        Normalized on the way in; None is the rest pose.

    Returns
    -------
    (J, 4) float ndarray

    Raises
    ------
    FitError
        A joint's quaternion is zero or not finite.
    TemplateError
        A joint name the template does not have.
    """
    out = np.tile(np.array(IDENTITY), (len(template.joints), 1))
    for name, q in (pose or {}).items():
        try:
            out[template.index(name)] = quat_normalize(q)
        except ValueError as error:
            raise FitError(f"joint {name!r}: {error}") from None
    return out


def global_rotations(template: Template, pose: Pose | None) -> np.ndarray:
    """(J, 3, 3) global rotation of every joint (parent's global times local).

    Parameters
    ----------
    template, pose
        As for ``pose_array``.

    Returns
    -------
    (J, 3, 3) float ndarray
        Rotation matrices in template order.
    """
    local = pose_array(template, pose)
    out = np.empty((len(local), 3, 3))
    for i, parent in enumerate(template.parents):
        rotation = quat_to_matrix(local[i])
        out[i] = rotation if parent < 0 else out[parent] @ rotation
    return out


def forward_kinematics(template: Template, pose: Pose | None = None) -> np.ndarray:
    """(J, 3) model positions of the joints; the root is at the origin.

    Parameters
    ----------
    template : Template
        The skeleton: joints in parent-first order with rest offsets.
    pose : dict of str to (w, x, y, z), optional
        Local rotation per joint (unit quaternions); missing joints, or all when None, are
        at rest.

    Returns
    -------
    (J, 3) float64 ndarray
        Model coordinates (x forward, y up, z towards the side camera), rows in
        ``template.names`` order.

    Examples
    --------
    >>> from herdstudio.core.pose.skeleton import load_template
    >>> horse = load_template("horse")
    >>> positions = forward_kinematics(horse)
    >>> positions.shape == (len(horse.names), 3), positions[0].tolist()
    (True, [0.0, 0.0, 0.0])
    """
    rotations = global_rotations(template, pose)
    positions = np.zeros((len(template.joints), 3))
    for i, parent in enumerate(template.parents):
        if parent >= 0:
            positions[i] = positions[parent] + rotations[parent] @ template.offsets[i]
    return positions


def skeleton_2d(template: Template, pose: Pose | None, axis: ViewAxis) -> np.ndarray:
    """(J, 2) model-2D joint positions: forward kinematics projected along ``axis``.

    Parameters
    ----------
    template : Template
        The skeleton.
    pose : dict of str to (w, x, y, z) or None
        Local rotation per joint; None is the rest pose.
    axis : {"side", "top", "front"} or (x, y, z)
        The direction from the animal to the camera.

    Returns
    -------
    (J, 2) float64 ndarray
        Model-2D (u, v) = (p . right, p . up) with v up; ``Placement.apply`` maps them to
        image pixels (x right, y down).
    """
    return view_basis(axis).project(forward_kinematics(template, pose))


# --- placement ------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Placement:
    """Maps model-2D (u, v) to image (x, y): x = tx + f*scale*u, y = ty - scale*v.

    f = -1 when ``flip`` (the animal faces left), else +1; (tx, ty) is where the root lands.

    Attributes
    ----------
    tx, ty : float
        Image pixels.
    scale : float
        Pixels per model unit.
    flip : bool
    """

    tx: float
    ty: float
    scale: float
    flip: bool = False

    def __post_init__(self) -> None:
        for name in ("tx", "ty", "scale"):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "flip", bool(self.flip))

    def apply(self, uv: np.ndarray) -> np.ndarray:
        """(..., 2) model-2D points to image pixels.

        Parameters
        ----------
        uv : (..., 2) float array_like
            Model 2-D, v up.

        Returns
        -------
        (..., 2) float ndarray
            Image (x, y), y down.
        """
        uv = np.asarray(uv, float)
        f = -1.0 if self.flip else 1.0
        return np.stack(
            [self.tx + f * self.scale * uv[..., 0], self.ty - self.scale * uv[..., 1]], -1
        )

    def as_dict(self) -> dict[str, float]:
        """The placement as stored in a project (``flip`` as 0.0 or 1.0).

        Returns
        -------
        dict of str to float
            Keys ``tx``, ``ty``, ``scale``, ``flip``.
        """
        return {"tx": self.tx, "ty": self.ty, "scale": self.scale, "flip": float(self.flip)}

    @classmethod
    def from_dict(cls, data: Mapping[str, float]) -> Placement:
        """The placement of an ``as_dict`` mapping.

        Parameters
        ----------
        data : mapping of str to float
            ``tx``, ``ty``, ``scale`` and ``flip``; other keys are ignored.

        Returns
        -------
        Placement

        Raises
        ------
        FitError
            A key missing or a value that is not a number.

        Examples
        --------
        >>> Placement.from_dict({"tx": 10, "ty": 20, "scale": 2, "flip": 1.0})
        Placement(tx=10.0, ty=20.0, scale=2.0, flip=True)
        """
        try:
            return cls(
                float(data["tx"]), float(data["ty"]), float(data["scale"]), bool(data["flip"])
            )
        except (KeyError, TypeError, ValueError):
            raise FitError(
                f"a placement needs tx, ty, scale and flip, not {dict(data)!r}"
            ) from None

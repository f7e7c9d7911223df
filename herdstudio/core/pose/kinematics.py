"""Forward kinematics of a template, its projection along a view axis, and the 2-D placement.

Conventions: a pose maps joint names to local rotations, unit quaternions (w, x, y, z; see
``quaternions``) that turn the bones below the joint (see ``skeleton``). ``skeleton_2d``
projects the joints onto the picture plane of a view axis (see ``view_axes``) as model-2D
(u, v), v up; a ``Placement`` maps them to image pixels (x right, y down, pixel centres at
integers).

In-plane poses (``PlanarChain``): every fitted rotation is a rotation about the view axis
expressed in the parent joint's frame (the parent's global rotation applied to the axis'
inverse). All global rotations are then rotations about the one view axis, so they
commute and the projection of the 3-D forward kinematics is exactly a planar chain whose
bone vectors are the projected rest offsets turned by the summed angles -- the same for
every view axis, and starting from any base pose, not only the rest pose.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from herdstudio.core.errors import FitError
from herdstudio.core.pose.quaternions import quat_normalize, quat_to_matrix
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.pose.view_axes import view_basis
from herdstudio.core.project.model import ViewAxis

Pose = Mapping[str, tuple[float, float, float, float]]
IDENTITY = (1.0, 0.0, 0.0, 0.0)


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
    >>> from herdstudio.core.pose.template_json import load_template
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

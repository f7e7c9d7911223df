"""The in-plane parameterisation of a pose, and the joint limits it searches within.

``PlanarChain``: a template's pose as one angle per joint about the view axis, on top of a
base pose (see ``kinematics``, "In-plane poses"). Its limits: a template gives each
joint's in-plane range per named view (side, top, front); a view along a named axis uses
its own; an oblique axis sees each named view's turn foreshortened, and a joint may turn
as far as any of those projections reaches (``joint_limits``).
"""

from __future__ import annotations

import math

import numpy as np

from herdstudio.core.pose.kinematics import Pose, global_rotations, pose_array
from herdstudio.core.pose.quaternions import quat_about, quat_multiply, quat_normalize, twist_angle
from herdstudio.core.pose.skeleton import LIMIT_VIEWS, Template
from herdstudio.core.pose.view_axes import NAMED_VECTORS, view_axis_vector, view_basis
from herdstudio.core.project.model import ViewAxis


def limit_view(axis: ViewAxis) -> tuple[str, float]:
    """The named view whose limits apply to ``axis`` (the nearest one) and its sign.

    The sign is -1 when the axis looks from the opposite side, which mirrors the angles.

    Parameters
    ----------
    axis : {"side", "top", "front"} or (x, y, z)
        The view axis.

    Returns
    -------
    name : {"side", "top", "front"}
        The nearest named view.
    sign : float
        +1.0 or -1.0.
    """
    a = view_axis_vector(axis)
    dots = {name: float(np.dot(a, NAMED_VECTORS[name])) for name in LIMIT_VIEWS}
    name = max(dots, key=lambda n: abs(dots[n]))
    return name, 1.0 if dots[name] >= 0 else -1.0


def joint_limits(template: Template, axis: ViewAxis) -> tuple[np.ndarray, np.ndarray]:
    """Per-joint (min, max) in-plane angles in radians for a view (+-inf: unlimited).

    A named view's limits apply as they are. An oblique axis ``a`` sees each named view
    ``n``'s turn t foreshortened to the in-plane angle ``atan2(sin t |a . n|, cos t)``, so a
    joint may turn as far as any of those projections reaches (their union; a view whose
    limits the joint does not give leaves it unlimited when that view is the nearest).

    Parameters
    ----------
    template : Template
        The skeleton and its per-view limits (degrees).
    axis : {"side", "top", "front"} or (x, y, z)
        The view axis.

    Returns
    -------
    lo, hi : (J,) float64 ndarray
        Radians, -inf / +inf where a joint is not limited.
    """
    a = view_axis_vector(axis)
    nearest, _ = limit_view(axis)
    lo = np.full(len(template.joints), -np.inf)
    hi = np.full(len(template.joints), np.inf)
    for i, joint in enumerate(template.joints):
        if nearest not in joint.limits:
            continue
        ranges = []
        for view, (first, last) in joint.limits.items():
            dot = float(np.dot(a, NAMED_VECTORS[view]))
            if abs(dot) < 1e-6:
                continue
            ends = (math.radians(first), math.radians(last))
            ends = ends if dot > 0 else (-ends[1], -ends[0])
            ranges.append([math.atan2(math.sin(t) * abs(dot), math.cos(t)) for t in ends])
        lo[i], hi[i] = min(r[0] for r in ranges), max(r[1] for r in ranges)
    return lo, hi


class PlanarChain:
    """A template's pose as one in-plane angle per joint, on top of a base pose.

    ``theta[j]`` turns joint j about the view axis in its parent's frame; theta = 0 is
    the base pose (the rest pose by default). Positions in model 2-D are then
    ``A @ R(Theta[parent]) e`` with ``Theta = A @ theta`` (A: ancestors-or-self matrix)
    and ``e`` the projected base bone vectors, so evaluating a pose costs two small
    matrix products. ``tilts`` (radians per joint) records how far the base pose turned
    each joint out of the picture plane (``fit.tilt``), for the fit's pull towards rest.

    Parameters
    ----------
    template : Template
        The skeleton.
    axis : {"side", "top", "front"} or (x, y, z)
        The view axis the angles turn about.
    base : dict of str to (w, x, y, z), optional
        The pose theta = 0 stands for (the rest pose when None).
    tilts : (J,) float ndarray, optional
        How far ``base`` turns each joint out of the picture plane, radians.
    """

    def __init__(
        self,
        template: Template,
        axis: ViewAxis,
        base: Pose | None = None,
        *,
        tilts: np.ndarray | None = None,
    ):
        self.template = template
        self.basis = view_basis(axis)
        self.base = pose_array(template, base)
        n = len(template.joints)
        parents = template.parents
        rotations = global_rotations(template, base)
        self.rotations = rotations
        self.tilts = np.zeros(n) if tilts is None else np.asarray(tilts, float).copy()
        self.parents = parents
        self.ancestors = np.zeros((n, n))
        for j in range(n):
            k = j
            while k >= 0:
                self.ancestors[j, k] = 1.0
                k = parents[k]
        vectors = np.zeros((n, 3))
        self.local_axes = np.zeros((n, 3))
        for j in range(n):
            p = parents[j]
            frame = np.eye(3) if p < 0 else rotations[p]
            self.local_axes[j] = frame.T @ self.basis.axis
            if p >= 0:
                vectors[j] = rotations[p] @ template.offsets[j]
        self.offsets_2d = self.basis.project(vectors)
        self._ex, self._ey = self.offsets_2d[:, 0].copy(), self.offsets_2d[:, 1].copy()
        self._parent_or_self = np.maximum(parents, 0)
        self.base_angles = np.array(
            [twist_angle(self.base[j], self.local_axes[j]) for j in range(n)]
        )
        lo, hi = joint_limits(template, axis)
        self.lo = np.minimum(lo - self.base_angles, 0.0)
        self.hi = np.maximum(hi - self.base_angles, 0.0)
        self.lengths_2d = np.linalg.norm(self.offsets_2d, axis=1)
        has_children = np.zeros(n, bool)
        has_children[parents[parents >= 0]] = True
        self.has_children = has_children

    def positions(self, theta: np.ndarray) -> np.ndarray:
        """(J, 2) model-2D joint positions for in-plane angles ``theta``.

        Parameters
        ----------
        theta : (J,) float ndarray
            Radians on top of the base pose, per joint in template order.

        Returns
        -------
        (J, 2) float ndarray
            (u, v), v up; the root at the origin.
        """
        turn = (self.ancestors @ theta)[self._parent_or_self]
        c, s = np.cos(turn), np.sin(turn)
        ex, ey = self._ex, self._ey  # zero for the root, which has no bone
        bones = np.empty((len(turn), 2))
        bones[:, 0] = c * ex - s * ey
        bones[:, 1] = s * ex + c * ey
        return self.ancestors @ bones

    def total_angles(self, theta: np.ndarray) -> np.ndarray:
        """In-plane angle of every joint relative to rest (base angle + theta).

        Parameters
        ----------
        theta : (J,) float ndarray
            Radians.

        Returns
        -------
        (J,) float ndarray
            Radians.
        """
        return self.base_angles + theta

    def pose(self, theta: np.ndarray) -> dict[str, tuple[float, float, float, float]]:
        """The 3-D pose (joint -> unit quaternion) of in-plane angles ``theta``.

        Parameters
        ----------
        theta : (J,) float ndarray
            Radians on top of the base pose.

        Returns
        -------
        dict of str to (w, x, y, z)
            Every joint, local rotations with w >= 0.
        """
        out = {}
        for j, name in enumerate(self.template.names):
            turn = quat_about(self.local_axes[j], float(theta[j]))
            q = quat_normalize(quat_multiply(turn, self.base[j]))
            if q[0] < 0:
                q = -q
            out[name] = tuple(float(c) for c in q)
        return out

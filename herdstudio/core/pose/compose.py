"""A 3-D motion from the fits of one view, or composed from two linked views.

One view: each frame's fitted pose as it is (rotations about that view's axis only),
over the full cycle (a half cycle mirrored: a..b..a, the ends not repeated).

Two linked views (axes a1 of ``link.views[0]``, a2 of ``link.views[1]``): both full
cycles are resampled (slerp) to the link's common length L and frame i of the first is
paired with frame ``link.pairs[i][1]`` of the second. An in-plane fit turns each joint
about its view axis in the parent joint's frame; a fit that foreshortens (``fit.tilt``)
also tilts the bones that lean out of its picture plane. Per joint and frame the two
rotation vectors are combined (``combine_rotations``): each view is trusted along its own
axis (weight 1), across it where its bones may tilt (weight ``TILT_WEIGHT``) and, where
its bones lie in its picture plane, against any turn out of that plane (weight
``FLAT_WEIGHT``: it saw them at full length), so a turn seen by both views counts once
and one view's turn of a bone that the other saw unturned is not taken whole. For
in-plane fits along perpendicular axes, without that evidence, this is to first order
the product

    q = q1 * q2 = R(a1, t1) R(a2, t2)

(``compose_rotations``: the second view's rotation first, both about axes fixed in the
parent's frame). Assumptions, so a user knows what the 3-D motion can and cannot be:
(1) both views use templates with the same joints (the first view's template is the
skeleton; joints only it has keep the first view's rotation); (2) the views' axes stand
for the joints' parent frames (exact at rest and for turns about the axes themselves);
(3) the combination is linear in the rotation vectors, off at second order in the
angles; (4) a turn about a direction neither view sees (a1 x a2 when no bone tilts)
stays zero; (5) a tilt's sign is the one that keeps a bone on the side of the picture
plane it leans to in the template (a silhouette cannot tell the two apart).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from herdstudio.core.errors import LinkError
from herdstudio.core.pose.fit.tilt import flat_joints, tilt_joints
from herdstudio.core.pose.kinematics import pose_array
from herdstudio.core.pose.linking_cycle import full_cycle, resample_cycle, resample_positions
from herdstudio.core.pose.planar import PlanarChain
from herdstudio.core.pose.posing import view_template
from herdstudio.core.pose.quaternions import quat_multiply
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.pose.view_axes import view_axis_vector
from herdstudio.core.project.model import Project

FrameSource = tuple[str, str, float]


@dataclass(frozen=True, eq=False)
class Motion:
    """Local joint rotations (L, J, 4) over the template, one row per frame of the cycle.

    ``sources[view][i] = (snapshot_a, snapshot_b, t)``: frame i of ``view`` lies a share t
    of the way from snapshot a to snapshot b of its full cycle (for the root's path).

    Attributes
    ----------
    template : Template
        J joints; the first view's template for a linked motion.
    rotations : (L, J, 4) float ndarray
        Unit quaternions (w, x, y, z), local to each parent joint.
    views : tuple of str
        One view id, or the link's two.
    sources : dict of str to tuple of (str, str, float)
        L entries per view.
    """

    template: Template
    rotations: np.ndarray
    views: tuple[str, ...]
    sources: dict[str, tuple[FrameSource, ...]]

    @property
    def frames(self) -> int:
        """L, the number of frames."""
        return len(self.rotations)


def compose_rotations(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Per joint and frame ``q1 * q2`` (the second view's rotation first), unit length.

    Parameters
    ----------
    first, second : (..., 4) float array_like
        Quaternions (w, x, y, z); the leading shapes broadcast.

    Returns
    -------
    (..., 4) float ndarray
    """
    q = quat_multiply(np.asarray(first, float), np.asarray(second, float))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


TILT_WEIGHT = 0.5  # a view's out-of-plane turn (foreshortening) against its in-plane one
FLAT_WEIGHT = 1.0  # a view's evidence against turning a bone it sees at full length
_UNSEEN = 1e-6  # the weight of a turn a view cannot see (keeps the system solvable)


def combine_rotations(
    first: np.ndarray, second: np.ndarray, axes: Sequence[np.ndarray], tilting: np.ndarray
) -> np.ndarray:
    """Per joint and frame the rotation both views' fits agree on best, unit length.

    Each view's rotation vector r_v is trusted along its own axis a_v (the in-plane turn)
    with weight 1 and across it (the tilt out of the picture, ``fit.tilt``, or no turn
    out of it for bones seen at full length) with weight ``tilting[v, j]`` (see
    ``tilt_weights``; 0 where view v cannot tell): r is the weighted least
    squares ``sum_v M_v (r - r_v) = 0``, ``M_v = a a' + w (I - a a')``. A turn seen by
    both views is counted once, not twice as ``compose_rotations`` would; for in-plane
    fits along perpendicular axes it is ``t1 a1 + t2 a2``, that product to first order.

    Parameters
    ----------
    first, second : (..., J, 4) float array_like
        Local rotations of the two views' fits (w, x, y, z), the same joints.
    axes : two (3,) unit vectors
        The views' axes (towards each camera), in the parent joints' frames.
    tilting : (2, J) float array_like
        The out-of-plane weight of each view and joint (``tilt_weights``).

    Returns
    -------
    (..., J, 4) float ndarray
        Unit quaternions (w, x, y, z).
    """
    rotations = [_log(np.asarray(q, float)) for q in (first, second)]
    eye = np.eye(3)
    system = np.zeros(np.shape(tilting)[1:] + (3, 3))
    target = np.zeros(np.shape(rotations[0]))
    for r, axis, weights in zip(rotations, axes, np.asarray(tilting, float), strict=True):
        a = np.asarray(axis, float)
        along = np.outer(a, a)
        m = along + (weights[:, None, None] + _UNSEEN) * (eye - along)  # (J, 3, 3)
        system = system + m
        target = target + np.einsum("jab,...jb->...ja", m, r)
    solved = np.einsum("jab,...jb->...ja", np.linalg.inv(system), target)
    return _exp(solved)


def tilt_weights(template: Template, axis, *, flat: float | None = None) -> np.ndarray:
    """(J,) each joint's out-of-plane weight in a view along ``axis``.

    ``TILT_WEIGHT`` where the fit may tilt the joint's bones (first-order evidence of the
    tilt), ``flat`` (default ``FLAT_WEIGHT``) where they lie in the picture plane: seen
    at full length, they contradict any large turn out of it (a turn by p shortens them
    by 1 - cos p). 0 where they are seen end-on, and for joints the fit cannot turn.

    Parameters
    ----------
    template : Template
    axis : {"side", "top", "front"} or (x, y, z)
    flat : float, optional

    Returns
    -------
    (J,) float ndarray
    """
    chain = PlanarChain(template, axis)
    active = [j for j in range(len(template.names)) if chain.has_children[j]]
    out = np.zeros(len(template.names))
    out[flat_joints(chain, active)] = FLAT_WEIGHT if flat is None else flat
    out[tilt_joints(chain, active)] = TILT_WEIGHT
    return out


def _log(q: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3) of unit quaternions (..., 4), the shorter way round."""
    q = q * np.where(q[..., :1] < 0, -1.0, 1.0)
    v = q[..., 1:]
    sin = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(sin, q[..., :1])
    return np.where(sin > 1e-12, v * angle / np.maximum(sin, 1e-12), 2.0 * v)


def _exp(r: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) of rotation vectors (..., 3)."""
    angle = np.linalg.norm(r, axis=-1, keepdims=True)
    half = 0.5 * angle
    scale = np.where(angle > 1e-12, np.sin(half) / np.maximum(angle, 1e-12), 0.5)
    return np.concatenate([np.cos(half), r * scale], axis=-1)


def frame_sources(order: Sequence[str], length: int) -> tuple[FrameSource, ...]:
    """Where each of ``length`` resampled frames falls between two snapshots of ``order``.

    Parameters
    ----------
    order : sequence of str
        A closed cycle of snapshot ids (the last is followed by the first).
    length : int

    Returns
    -------
    tuple of (str, str, float)
        ``length`` entries (snapshot a, snapshot b, t), t in [0, 1).

    Examples
    --------
    >>> frame_sources(["a", "b"], 4)
    (('a', 'b', 0.0), ('a', 'b', 0.5), ('b', 'a', 0.0), ('b', 'a', 0.5))
    """
    count = len(order)
    out = []
    for position in resample_positions(count, length):
        i = int(np.floor(position))
        out.append((order[i % count], order[(i + 1) % count], float(position - i)))
    return tuple(out)


def view_motion(project: Project, view_id: str) -> Motion:
    """The planar motion of one view's fitted cycle (full cycle, frames as fitted).

    Parameters
    ----------
    project : Project
        Read only.
    view_id : str

    Returns
    -------
    Motion
        One frame per snapshot of the full cycle.

    Raises
    ------
    LinkError
        The view has no cycle, or a snapshot of it has no fit.
    FitError
        An unknown view.
    TemplateError
        As for ``posing.view_template``.
    """
    template = view_template(project, view_id)
    order = _full_order(project, view_id)
    rotations = np.array([pose_array(template, project.fits[sid].pose) for sid in order])
    return Motion(template, rotations, (view_id,), {view_id: frame_sources(order, len(order))})


def linked_motion(project: Project) -> Motion:
    """The 3-D motion composed from the project's two linked views (see the module doc).

    Parameters
    ----------
    project : Project
        Read only: its link, both views' cycles and fits.

    Returns
    -------
    Motion
        ``len(link.pairs)`` frames over the first view's template.

    Raises
    ------
    LinkError
        No link, a view without a cycle, or a snapshot without a fit.
    FitError
        An unknown view.
    TemplateError
        As for ``posing.view_template``.
    """
    link = project.link
    if link is None:
        raise LinkError("the project has no link between two views: link them first")
    first, second = link.views
    length = len(link.pairs)
    template = view_template(project, first)
    other = view_template(project, second)
    orders = [_full_order(project, v) for v in (first, second)]
    arrays = [
        resample_cycle(np.array([pose_array(t, project.fits[s].pose) for s in order]), length)
        for t, order in ((template, orders[0]), (other, orders[1]))
    ]
    partner = np.array([k for _, k in link.pairs])
    second_rotations = np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (length, len(template.names), 1))
    shared = np.array([name in other.names for name in template.names])
    weights = np.zeros((2, len(template.names)))
    weights[0] = tilt_weights(template, project.views[first].axis)
    tilt_b = tilt_weights(other, project.views[second].axis)
    for j, name in enumerate(template.names):
        if shared[j]:
            second_rotations[:, j] = arrays[1][partner, other.index(name)]
            weights[1, j] = tilt_b[other.index(name)]
    axes = [view_axis_vector(project.views[v].axis) for v in (first, second)]
    rotations = combine_rotations(arrays[0], second_rotations, axes, weights)
    rotations[:, ~shared] = arrays[0][:, ~shared]  # joints only the first view has
    sources_b = frame_sources(orders[1], length)
    return Motion(
        template,
        rotations,
        (first, second),
        {
            first: frame_sources(orders[0], length),
            second: tuple(sources_b[k] for k in partner),
        },
    )


def _full_order(project: Project, view_id: str) -> list[str]:
    cycle = project.cycles.get(view_id)
    if cycle is None or not cycle.order:
        raise LinkError(f"view {view_id!r} has no motion cycle: order its snapshots first")
    missing = [sid for sid in cycle.order if sid not in project.fits]
    if missing:
        raise LinkError(
            f"view {view_id!r}: snapshot(s) {', '.join(missing)} have no fitted skeleton; "
            "fit them first"
        )
    return full_cycle(cycle.order, cycle.kind)

"""Foreshortening for the fit: turning a bone out of the picture plane.

An in-plane fit can only turn a bone about the view axis, so a bone swinging towards
the camera (shorter in the picture) is explained by a wrong turn. A *tilt* of joint j
turns its bones about the in-plane axis perpendicular to their projected direction
(through the joint): the projection keeps its direction and gets shorter or longer.
Only bones that already lean out of the picture plane (depth between ``DEPTH_MIN`` and
``DEPTH_MAX`` of their length) may tilt: their projected length changes to first order
and with a sign the silhouette can tell, while tilting a bone lying in the plane would
only shorten it whichever way it turned (a free way to game the IoU) and a bone seen
end-on has no direction to tilt across. The tilt stays within the template's limits
for the view that looks along the tilt axis (a tilt in the side view about x is an
in-plane turn of the front view).

A tilted pose is a new base pose of a ``PlanarChain``: the in-plane search then goes on
from it exactly (see ``kinematics``), and the stored pose is plain quaternions.
"""

from __future__ import annotations

import math

import numpy as np

from herdstudio.core.pose.planar import PlanarChain, joint_limits
from herdstudio.core.pose.quaternions import quat_about, quat_multiply, quat_normalize

DEPTH_MIN, DEPTH_MAX = 0.25, 0.97  # |depth| / length of the bones a joint may tilt
UNLIMITED = math.radians(60.0)  # the tilt range of a joint without limits for that view


def tilt_joints(chain: PlanarChain, active: list[int]) -> list[int]:
    """Active non-root joints whose bones lean out of the picture plane (parent first).

    In-plane turns keep a bone's depth, so this holds for every pose of the chain.

    Parameters
    ----------
    chain : PlanarChain
    active : list of int
        Joint indices the search may turn.

    Returns
    -------
    list of int
        The joints of ``active`` whose summed child bones have a depth (along the view
        axis) between ``DEPTH_MIN`` and ``DEPTH_MAX`` of their length, in ``active``'s order.
    """
    out = []
    for j in active:
        vector = _bone_vector(chain, j, chain.rotations)
        if chain.parents[j] < 0 or vector is None:
            continue
        depth = abs(float(vector @ chain.basis.axis)) / float(np.linalg.norm(vector))
        if DEPTH_MIN <= depth <= DEPTH_MAX:
            out.append(j)
    return out


def flat_joints(chain: PlanarChain, active: list[int]) -> list[int]:
    """Active joints (the root too) whose summed child bones lie in the picture plane.

    Parameters
    ----------
    chain : PlanarChain
    active : list of int
        Joint indices the search may turn.

    Returns
    -------
    list of int
        The joints of ``active`` whose bones' depth (along the view axis) is under
        ``DEPTH_MIN`` of their length: the view sees them at full length.
    """
    out = []
    for j in active:
        vector = _bone_vector(chain, j, chain.rotations)
        if vector is None:
            continue
        depth = abs(float(vector @ chain.basis.axis)) / float(np.linalg.norm(vector))
        if depth < DEPTH_MIN:
            out.append(j)
    return out


def tilt_range(chain: PlanarChain, j: int) -> tuple[float, float]:
    """(lo, hi) of the further tilt of joint j (radians), 0 inside; (0, 0) if it cannot.

    Parameters
    ----------
    chain : PlanarChain
        Its ``tilts`` are the tilt already taken.
    j : int
        Joint index.

    Returns
    -------
    lo, hi : float
        The template's limits for the view along the tilt axis (``UNLIMITED`` where it
        gives none) less the tilt already taken; ``lo <= 0 <= hi``.
    """
    axis = _tilt_axis(chain, j)
    if axis is None:
        return 0.0, 0.0
    lo, hi = joint_limits(chain.template, axis)
    lo_j = lo[j] if np.isfinite(lo[j]) else -UNLIMITED
    hi_j = hi[j] if np.isfinite(hi[j]) else UNLIMITED
    return min(lo_j - chain.tilts[j], 0.0), max(hi_j - chain.tilts[j], 0.0)


def tilted_chain(chain: PlanarChain, theta: np.ndarray, deltas: dict[int, float]) -> PlanarChain:
    """The chain whose base is the pose of ``theta`` with each joint j of ``deltas``
    tilted by ``deltas[j]`` radians (each about its own axis in that pose).

    Parameters
    ----------
    chain : PlanarChain
    theta : (J,) float ndarray
        In-plane angles (radians) on top of ``chain``'s base.
    deltas : dict of int to float
        Joint index to tilt; joints seen end-on are left untilted.

    Returns
    -------
    PlanarChain
        Along the same axis, ``tilts`` increased by the tilts applied.
    """
    pose = chain.pose(theta)
    tilts = chain.tilts.copy()
    rotations = _global_rotations(chain, theta)
    for j, delta in deltas.items():
        axis = _tilt_axis(chain, j, theta)
        if axis is None or delta == 0.0:
            continue
        frame = rotations[chain.parents[j]]
        name = chain.template.names[j]
        q = quat_normalize(quat_multiply(quat_about(frame.T @ axis, delta), pose[name]))
        pose[name] = tuple(float(c) for c in (q if q[0] >= 0 else -q))
        tilts[j] += delta
    return PlanarChain(chain.template, chain.basis.axis, pose, tilts=tilts)


def same_side(before: PlanarChain, after: PlanarChain, joints) -> bool:
    """Whether every joint's bones lean towards the same side of the picture plane in
    both chains' base poses: a silhouette cannot tell a bone leaning towards the camera
    from one leaning away, so a tilt may not carry a bone across (the fit keeps the
    template's side).

    Parameters
    ----------
    before, after : PlanarChain
        Along the same view axis.
    joints : iterable of int

    Returns
    -------
    bool
        False also where a joint has no bone or a bone lies in the picture plane.
    """
    view = before.basis.axis
    for j in joints:
        old = _bone_vector(before, j, before.rotations)
        new = _bone_vector(after, j, after.rotations)
        if old is None or new is None or float(old @ view) * float(new @ view) <= 0:
            return False
    return True


def tilt_groups(
    chain: PlanarChain, joints: list[int], theta: np.ndarray | None = None
) -> list[dict[int, float]]:
    """The tilting joints as groups {joint: sign}: a mirror pair tilts together, as each
    other's mirror image (in a side view the two wings cover each other, so neither
    could shorten alone), a joint without a tilting partner alone.

    Parameters
    ----------
    chain : PlanarChain
    joints : list of int
        The tilting joints (``tilt_joints``).
    theta : (J,) float ndarray, optional
        In-plane angles (radians) the tilt axes are taken at; the base pose when None.

    Returns
    -------
    list of dict of int to float
        Each group maps its joints to +1.0 or -1.0, the sign its tilt is applied with.
    """
    template = chain.template
    mirror = np.diag([1.0, 1.0, -1.0])  # the templates' mirror plane is x-y
    groups, seen = [], set()
    for j in joints:
        if j in seen:
            continue
        name = template.joints[j].mirror
        partner = template.index(name) if name is not None else None
        seen.update({j, partner})
        axes = [_tilt_axis(chain, k, theta) for k in (j, partner)] if partner in joints else []
        if not axes or any(a is None for a in axes):
            groups += [{k: 1.0} for k in (j, partner) if k in joints]
            continue
        same = float(axes[1] @ -(mirror @ axes[0]))  # the mirror image of a turn about n
        groups.append({j: 1.0, partner: 1.0 if same >= 0 else -1.0})  # turns about -M n
    return groups


def _tilt_axis(chain: PlanarChain, j: int, theta: np.ndarray | None = None) -> np.ndarray | None:
    """The world tilt axis of joint j (in-plane, across its bones), None when seen end-on."""
    rotations = chain.rotations if theta is None else _global_rotations(chain, theta)
    vector = _bone_vector(chain, j, rotations)
    if vector is None:
        return None
    view = chain.basis.axis
    across = np.cross(view, vector - (vector @ view) * view)
    norm = float(np.linalg.norm(across))
    if norm < (1.0 - DEPTH_MAX) * float(np.linalg.norm(vector)):
        return None
    return across / norm


def _bone_vector(chain: PlanarChain, j: int, rotations: np.ndarray) -> np.ndarray | None:
    """The world vector of joint j's bones (summed over its children), None if none."""
    children = np.flatnonzero(chain.parents == j)
    if children.size == 0:
        return None
    vector = rotations[j] @ chain.template.offsets[children].sum(axis=0)
    return vector if float(np.linalg.norm(vector)) > 1e-9 else None


def _global_rotations(chain: PlanarChain, theta: np.ndarray) -> np.ndarray:
    """(J, 3, 3) global rotations of the pose of ``theta``: each joint's turn about the
    view axis applied on top of the base (all turns are about the one world axis)."""
    total = chain.ancestors @ theta
    x, y, z = chain.basis.axis
    cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    outer = np.outer(chain.basis.axis, chain.basis.axis)
    c, s = np.cos(total)[:, None, None], np.sin(total)[:, None, None]
    turns = np.eye(3) * c + s * cross + (1 - c) * outer  # Rodrigues, one per joint
    return turns @ chain.rotations

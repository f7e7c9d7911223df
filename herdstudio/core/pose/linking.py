"""Linking the motion cycles of two views so that they play in sync (report §4.1).

A half cycle is first made full by mirroring it in time (a -> ... -> b -> ... -> a, the
ends not repeated); the two full cycles are resampled to a common length L; every
cyclic shift s, in both directions, is scored, and the cheapest wins. The forward
direction pairs frame i of the first cycle with frame (i + s) mod L of the second, the
reversed one with (s - i) mod L. Two scores (``method``):

``"shared"`` (the default where it applies): both views' positions along the direction
they both see (``linking_shared.compared_direction``: ``d = a1 x a2``, or the body's
forward axis for two level views that both see it). With the silhouettes
(``ViewCycle.masks``, as the project has them), each drawn bone's observable is the mean
position along it of the silhouette pixels nearest to it (``bone_observables``): what the
photo shows of that limb, so a bone the in-plane fit turned the wrong way to stand in for
foreshortening still reports where its limb is. Without silhouettes it is each joint's
fitted position (``observables``). Both are relative to the root and in body lengths (the
largest extent of the rest skeleton); each is resampled linearly, its mean over the cycle
taken out, and the cost of a shift is the root mean square of the differences over frames
and bones. It sees which way a joint bends, not only how far.

``"report"``: Eq. 7 over the fits' quaternions,
``C(s) = sum_i sum_joints d(A_i, B_(i+s) mod L)``, ``d(q, q') = 1 - <q, q'>^2`` (Eq. 8),
resampled by slerp. Two in-plane rotations about different axes give
``<R_z(t), R_y(p)> = cos(t/2) cos(p/2)``: Eq. 8 sees how far a joint bends, never which
way, so it is only sound for two views along (nearly) the same axis; ``"auto"`` uses it
there (axes within ``PARALLEL_DEGREES``) and ``"shared"`` everywhere else.

Confidence: ``1 - best / rival``, how much the best shift beats its rival: the cheaper of
the best shift of the same direction outside the chosen shift's neighbours (+-1 frame,
for cycles of at least ``linking_cost.NEIGHBOURS_FROM`` frames) and the best shift of the
other direction (left out when a cycle is a mirrored half cycle, which plays the same both
ways). A link with confidence below ``AMBIGUOUS_BELOW`` is ``ambiguous``: two clearly
different alignments explain the views about equally well (within 10%). A cycle of fewer
than ``quality.MIN_FRAMES`` frames shows no gait to sync (three standing animals, say): its
link has confidence 0 and is ambiguous, whatever the costs say.

The resampling lives in ``linking_cycle``, the shift costs, confidence and frame pairs in
``linking_cost``, the shared direction and observables in ``linking_shared``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from herdstudio.core.errors import LinkError
from herdstudio.core.order.quality import MIN_FRAMES
from herdstudio.core.pose.kinematics import Placement, Pose, pose_array
from herdstudio.core.pose.linking_cost import (
    link_confidence,
    pose_distances,
    position_distances,
    shift_costs,
    shift_pairs,
)
from herdstudio.core.pose.linking_cycle import full_cycle, resample_cycle, resample_values
from herdstudio.core.pose.linking_shared import (
    PARALLEL_DEGREES,
    bone_observables,
    compared_direction,
    observables,
)
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.project.model import CycleKind, ViewAxis

METHODS = ("auto", "shared", "report")
AMBIGUOUS_BELOW = 0.1


@dataclass(frozen=True, eq=False)
class LinkResult:
    """The best shift and direction, the cost of every shift and the frame pairs.

    ``costs`` are those of the chosen direction (``costs_forward``/``costs_reversed``
    both are kept for plotting); ``pairs[i] = (i, k)`` pairs frame i of the first
    resampled full cycle with frame k of the second; ``length`` is L; ``method`` is
    ``"shared"`` or ``"report"``; ``direction`` the one compared along (None for Eq. 8).

    Attributes
    ----------
    shift : int
        In [0, L).
    reversed : bool
    costs, costs_forward, costs_reversed : (L,) float ndarray
        Cost of each shift s in [0, L).
    pairs : tuple of (int, int)
        L pairs.
    length : int
    method : {"shared", "report"}
    confidence : float
        In [0, 1] (see the module doc).
    ambiguous : bool
    direction : (x, y, z) tuple of float or None
    """

    shift: int
    reversed: bool
    costs: np.ndarray
    costs_forward: np.ndarray
    costs_reversed: np.ndarray
    pairs: tuple[tuple[int, int], ...]
    length: int
    method: str = "report"
    confidence: float = 0.0
    ambiguous: bool = True
    direction: tuple[float, float, float] | None = None


@dataclass(frozen=True, eq=False)
class ViewCycle:
    """One view's cycle for linking: its template, view axis, fitted poses in order, kind.

    With ``masks`` (bool silhouettes, one per pose) and ``placements`` (each fit's
    placement on its mask) the shared link reads the silhouettes (``bone_observables``);
    without, the fitted joints (``observables``).

    Attributes
    ----------
    template : Template
    axis : {"side", "top", "front"} or (x, y, z)
    poses : sequence of dict of str to (w, x, y, z)
        The fitted poses in cycle order (a half cycle not yet mirrored).
    kind : {"full", "half"}
    masks : sequence of (H, W) bool ndarray, optional
    placements : sequence of Placement, optional
    """

    template: Template
    axis: ViewAxis
    poses: Sequence[Pose]
    kind: CycleKind = "full"
    masks: Sequence[np.ndarray] | None = None
    placements: Sequence[Placement] | None = None


def link_cycles(
    poses_a: np.ndarray,
    poses_b: np.ndarray,
    *,
    kind_a: CycleKind = "full",
    kind_b: CycleKind = "full",
    length: int | None = None,
) -> LinkResult:
    """Eq. 7-8 (``method="report"``) on two cycles of poses (N, J, 4) over the same J joints.

    ``length`` is the common length (default: the longer full cycle's).

    Parameters
    ----------
    poses_a, poses_b : (N, J, 4) float ndarray
        Each frame's unit quaternions (w, x, y, z) over the same J joints, in cycle order.
    kind_a, kind_b : {"half", "full"}
        A half cycle is made full by mirroring before aligning.
    length : int, optional
        The common length L both full cycles are resampled to.

    Returns
    -------
    LinkResult
        The best shift and direction (Eq. 8) and the cost of every shift (Eq. 7).

    Raises
    ------
    LinkError
        Pose arrays of different joints, an empty cycle, or an unknown kind.
    """
    poses_a, poses_b = np.asarray(poses_a, float), np.asarray(poses_b, float)
    if poses_a.ndim != 3 or poses_b.ndim != 3 or poses_a.shape[1:] != poses_b.shape[1:]:
        raise LinkError(
            f"the two cycles must hold poses of the same joints, not shapes "
            f"{poses_a.shape} and {poses_b.shape}"
        )
    full_a, full_b, length = _full_pair(poses_a, poses_b, kind_a, kind_b, length)
    a, b = resample_cycle(full_a, length), resample_cycle(full_b, length)
    forward, backward = shift_costs(pose_distances(a, b))
    frames = min(len(poses_a), len(poses_b))
    return _result(forward, backward, "report", "half" in (kind_a, kind_b), None, frames)


def link_observables(
    values_a: np.ndarray,
    values_b: np.ndarray,
    *,
    kind_a: CycleKind = "full",
    kind_b: CycleKind = "full",
    length: int | None = None,
    direction: np.ndarray | None = None,
) -> LinkResult:
    """The shared-observable link (``method="shared"``) of two cycles of (N, J) observables.

    Each joint's mean over the cycle is taken out first (a different body tilt or limb
    held differently in the two fits is posture, not timing); costs are the RMS
    difference (body lengths) over the L frames and J joints.

    Parameters
    ----------
    values_a, values_b : (N, J) float ndarray
        Each frame's observables (body lengths), in cycle order, over the same J.
    kind_a, kind_b : {"half", "full"}
        A half cycle is made full by mirroring before aligning.
    length : int, optional
        The common length L both full cycles are resampled to.
    direction : (3,) float ndarray, optional
        The direction compared along, recorded in the result.

    Returns
    -------
    LinkResult
        ``method="shared"``.

    Raises
    ------
    LinkError
        Arrays of different joints, an empty cycle, or an unknown kind.
    """
    values_a, values_b = np.asarray(values_a, float), np.asarray(values_b, float)
    if values_a.ndim != 2 or values_b.ndim != 2 or values_a.shape[1] != values_b.shape[1]:
        raise LinkError(
            f"the two cycles must hold the same joints, not shapes "
            f"{values_a.shape} and {values_b.shape}"
        )
    full_a, full_b, length = _full_pair(values_a, values_b, kind_a, kind_b, length)
    a, b = resample_values(full_a, length), resample_values(full_b, length)
    a, b = a - a.mean(axis=0), b - b.mean(axis=0)  # compare the motion, not the posture
    forward, backward = shift_costs(position_distances(a, b))
    forward, backward = np.sqrt(forward / length), np.sqrt(backward / length)
    d = None if direction is None else tuple(float(c) for c in direction)
    frames = min(len(values_a), len(values_b))
    return _result(forward, backward, "shared", "half" in (kind_a, kind_b), d, frames)


def link_views(
    a: ViewCycle,
    b: ViewCycle,
    *,
    method: str = "auto",
    joints: Sequence[str] | None = None,
    length: int | None = None,
    parallel_degrees: float = PARALLEL_DEGREES,
) -> LinkResult:
    """Link two views' fitted cycles by ``method`` (see the module doc) over shared joints.

    Parameters
    ----------
    a, b : ViewCycle
        The two views' fitted cycles (with masks and placements, the shared method reads
        the silhouettes).
    method : {"auto", "shared", "report"}
        ``"auto"``: Eq. 8 for (nearly) parallel axes, else ``"shared"``.
    joints : sequence of str, optional
        The joints compared (default: those both templates have).
    length : int, optional
        The common length L (default: the longer full cycle's).
    parallel_degrees : float
        Axes closer than this are parallel.

    Returns
    -------
    LinkResult
        The best shift and direction, every shift's cost, the confidence, the direction
        compared along (``linking_shared.compared_direction``).

    Raises
    ------
    LinkError
        An unknown method, no joint in common, ``"shared"`` for parallel axes, or a
        view without one mask and placement per pose.
    """
    if method not in METHODS:
        raise LinkError(f"unknown link method {method!r}: use one of {', '.join(METHODS)}")
    if joints is None:
        names_b = set(b.template.names)
        joints = [n for n in a.template.names if n in names_b]
    if not joints:
        raise LinkError("the two views' templates have no joint in common")
    direction = compared_direction(a.axis, b.axis, parallel_degrees=parallel_degrees)
    kinds = {"kind_a": a.kind, "kind_b": b.kind, "length": length}
    if method == "shared" and direction is None:
        raise LinkError(
            "the two view axes are (nearly) parallel, so they share no direction to compare "
            "along: use the report's method"
        )
    if method == "report" or direction is None:
        return link_cycles(_quaternions(a, joints), _quaternions(b, joints), **kinds)
    bones = [n for n in joints if _drawn(a.template, n) and _drawn(b.template, n)]
    if bones and all(v.masks is not None and v.placements is not None for v in (a, b)):
        values = [_silhouette_values(v, direction, bones) for v in (a, b)]
    else:
        values = [observables(v.template, v.poses, direction, joints, v.axis) for v in (a, b)]
    return link_observables(values[0], values[1], direction=direction, **kinds)


def _silhouette_values(view: ViewCycle, direction: np.ndarray, bones: Sequence[str]):
    """(N, B) ``bone_observables`` of every frame over the bones ending at ``bones``."""
    if len(view.masks) != len(view.poses) or len(view.placements) != len(view.poses):
        raise LinkError("a view to link needs one mask and one placement per fitted pose")
    index = [view.template.index(name) for name in bones]
    rows = [
        bone_observables(view.template, pose, placement, mask, view.axis, direction, index)
        for pose, placement, mask in zip(view.poses, view.placements, view.masks, strict=True)
    ]
    return np.array(rows, float).reshape(len(rows), len(index))


def _drawn(template: Template, name: str) -> bool:
    """Whether the bone ending at joint ``name`` is drawn (not the root, not a helper)."""
    index = template.index(name)
    return index > 0 and template.widths[index] > 0


def _quaternions(view: ViewCycle, joints: Sequence[str]) -> np.ndarray:
    """(N, J, 4) quaternions of ``joints`` in every pose of ``view``."""
    index = [view.template.index(name) for name in joints]
    rows = [pose_array(view.template, pose)[index] for pose in view.poses]
    return np.array(rows, float).reshape(len(rows), len(index), 4)


def _full_pair(a, b, kind_a, kind_b, length):
    """Both cycles made full, and the common length (default: the longer one's)."""
    if len(a) == 0 or len(b) == 0:
        raise LinkError("a cycle to link is empty")
    full_a = np.asarray(full_cycle(list(a), kind_a))
    full_b = np.asarray(full_cycle(list(b), kind_b))
    return full_a, full_b, length or max(len(full_a), len(full_b))


def _result(forward, backward, method, half, direction, frames: int) -> LinkResult:
    """The cheapest shift and direction, its confidence and frame pairs; ``frames`` is the
    shorter cycle's length before mirroring (under ``MIN_FRAMES``: no confidence)."""
    length = len(forward)
    best_f, best_b = int(np.argmin(forward)), int(np.argmin(backward))
    tolerance = 1e-9 * max(1.0, float(np.max(forward)))
    is_reversed = bool(backward[best_b] < forward[best_f] - tolerance)
    shift = best_b if is_reversed else best_f
    confidence = link_confidence(forward, backward, shift, is_reversed, direction_matters=not half)
    if frames < MIN_FRAMES:
        confidence = 0.0
    return LinkResult(
        shift=shift,
        reversed=is_reversed,
        costs=backward if is_reversed else forward,
        costs_forward=forward,
        costs_reversed=backward,
        pairs=shift_pairs(length, shift, is_reversed),
        length=length,
        method=method,
        confidence=confidence,
        ambiguous=confidence < AMBIGUOUS_BELOW,
        direction=direction,
    )

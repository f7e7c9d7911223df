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
for cycles of at least ``NEIGHBOURS_FROM`` frames) and the best shift of the other
direction (left out when a cycle is a mirrored half cycle, which plays the same both
ways). A link with confidence below ``AMBIGUOUS_BELOW`` is ``ambiguous``: two clearly
different alignments explain the views about equally well (within 10%). A cycle of fewer
than ``quality.MIN_FRAMES`` frames shows no gait to sync (three standing animals, say): its
link has confidence 0 and is ambiguous, whatever the costs say.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TypeVar

import numpy as np

from herdstudio.core.errors import LinkError
from herdstudio.core.order.quality import MIN_FRAMES
from herdstudio.core.pose.kinematics import Placement, Pose, pose_array
from herdstudio.core.pose.linking_shared import (
    PARALLEL_DEGREES,
    bone_observables,
    compared_direction,
    observables,
)
from herdstudio.core.pose.quaternions import slerp
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.project.model import CycleKind, Link, ViewAxis

T = TypeVar("T")
METHODS = ("auto", "shared", "report")
AMBIGUOUS_BELOW = 0.1
NEIGHBOURS_FROM = 6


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


def mirror_half(frames: Sequence[T]) -> list[T]:
    """A half cycle a..b made full: a..b followed by the way back, ends not repeated.

    Parameters
    ----------
    frames : sequence
        N items.

    Returns
    -------
    list
        2N - 2 items for N >= 2 (N for N < 2).

    Examples
    --------
    >>> mirror_half("abcd")
    ['a', 'b', 'c', 'd', 'c', 'b']
    """
    frames = list(frames)
    return frames + frames[-2:0:-1]


def full_cycle(frames: Sequence[T], kind: CycleKind) -> list[T]:
    """The frames of a full cycle: mirrored when ``kind == "half"``, else unchanged.

    Parameters
    ----------
    frames : sequence
    kind : {"half", "full"}

    Returns
    -------
    list

    Raises
    ------
    LinkError
        An unknown ``kind``.
    """
    if kind not in ("half", "full"):
        raise LinkError(f"unknown cycle kind {kind!r}: use 'half' or 'full'")
    return mirror_half(frames) if kind == "half" else list(frames)


def resample_positions(count: int, length: int) -> np.ndarray:
    """Where each of ``length`` evenly spaced samples falls in a closed cycle of ``count``.

    Parameters
    ----------
    count : int
        Frames in the cycle.
    length : int
        Samples wanted.

    Returns
    -------
    (length,) float ndarray
        Fractional frame indices in [0, count), the first 0.

    Examples
    --------
    >>> resample_positions(4, 8)
    array([0. , 0.5, 1. , 1.5, 2. , 2.5, 3. , 3.5])
    """
    return np.arange(length) * (count / length)


def resample_cycle(poses: np.ndarray, length: int) -> np.ndarray:
    """A closed cycle of poses (N, J, 4) resampled to (length, J, 4) by slerp.

    Parameters
    ----------
    poses : (N, J, 4) float array_like
        Unit quaternions (w, x, y, z); the last frame interpolates towards the first.
    length : int

    Returns
    -------
    (length, J, 4) float ndarray
        A copy of ``poses`` when N == length.

    Raises
    ------
    LinkError
        N == 0 or ``length < 1``.
    """
    poses = np.asarray(poses, float)
    count = len(poses)
    if count == 0 or length < 1:
        raise LinkError("cannot resample an empty cycle")
    if count == length:
        return poses.copy()
    out = np.empty((length, *poses.shape[1:]))
    for k, position in enumerate(resample_positions(count, length)):
        i = int(np.floor(position))
        t = position - i
        a, b = poses[i % count], poses[(i + 1) % count]
        out[k] = [slerp(qa, qb, t) for qa, qb in zip(a, b, strict=True)]
    return out


def resample_values(values: np.ndarray, length: int) -> np.ndarray:
    """A closed cycle of values (N, ...) resampled to (length, ...) by linear interpolation.

    Parameters
    ----------
    values : (N, ...) float array_like
    length : int

    Returns
    -------
    (length, ...) float ndarray

    Raises
    ------
    LinkError
        N == 0 or ``length < 1``.
    """
    values = np.asarray(values, float)
    count = len(values)
    if count == 0 or length < 1:
        raise LinkError("cannot resample an empty cycle")
    position = resample_positions(count, length)
    i = np.floor(position).astype(int)
    t = (position - i).reshape(-1, *([1] * (values.ndim - 1)))
    return (1 - t) * values[i % count] + t * values[(i + 1) % count]


def pose_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(La, Lb) matrix of Eq. 8 summed over joints between every pose of a and of b.

    Parameters
    ----------
    a : (La, J, 4) float array_like
        Unit quaternions (w, x, y, z).
    b : (Lb, J, 4) float array_like

    Returns
    -------
    (La, Lb) float ndarray
        Each entry in [0, J].
    """
    dots = np.einsum("ijc,kjc->ikj", np.asarray(a, float), np.asarray(b, float))
    return (1.0 - dots**2).sum(axis=2)


def position_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(La, Lb) matrix of mean squared differences of observables (L, J) over joints.

    Parameters
    ----------
    a : (La, J) float array_like
    b : (Lb, J) float array_like

    Returns
    -------
    (La, Lb) float ndarray
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    return ((a[:, None, :] - b[None, :, :]) ** 2).mean(axis=2)


def shift_costs(distances: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 7 for every shift: (forward, reversed) cost arrays from a square distance matrix.

    Parameters
    ----------
    distances : (L, L) float ndarray
        ``distances[i, k]`` between frame i of the first cycle and frame k of the second.

    Returns
    -------
    forward, reversed : (L,) float ndarray
        Entry s sums ``distances[i, (i + s) % L]``, resp. ``distances[i, (s - i) % L]``,
        over i.
    """
    length = len(distances)
    i = np.arange(length)
    shifts = np.arange(length)[:, None]
    forward = distances[i[None, :], (i[None, :] + shifts) % length].sum(axis=1)
    backward = distances[i[None, :], (shifts - i[None, :]) % length].sum(axis=1)
    return forward, backward


def link_confidence(
    forward: np.ndarray,
    backward: np.ndarray,
    shift: int,
    is_reversed: bool,
    *,
    direction_matters: bool = True,
) -> float:
    """``1 - best / rival`` in [0, 1] (see the module doc); 0 when nothing tells them apart.

    Parameters
    ----------
    forward, backward : (L,) float ndarray
        As from ``shift_costs``.
    shift : int
        The chosen shift.
    is_reversed : bool
        Whether the chosen shift is of ``backward``.
    direction_matters : bool
        False leaves the other direction out of the rivals (a mirrored half cycle).

    Returns
    -------
    float
        0 when there is no rival or the rival's cost is at most 1e-15.
    """
    chosen, other = (backward, forward) if is_reversed else (forward, backward)
    length = len(chosen)
    best = float(chosen[shift])
    reach = 1 if length >= NEIGHBOURS_FROM else 0
    near = {(shift + k) % length for k in range(-reach, reach + 1)}
    rivals = [float(c) for s, c in enumerate(chosen) if s not in near]
    if direction_matters:
        rivals.append(float(np.min(other)))
    if not rivals:
        return 0.0
    rival = min(rivals)
    if rival <= 1e-15:
        return 0.0
    return float(min(1.0, max(0.0, 1.0 - best / rival)))


def shift_pairs(length: int, shift: int, is_reversed: bool) -> tuple[tuple[int, int], ...]:
    """Frame pairs (i, k) of a shift: k = (i + shift) mod L, or (shift - i) mod L reversed.

    Parameters
    ----------
    length : int
        L.
    shift : int
    is_reversed : bool

    Returns
    -------
    tuple of (int, int)
        L pairs, i = 0 .. L - 1.

    Examples
    --------
    >>> shift_pairs(4, 1, False), shift_pairs(4, 1, True)
    (((0, 1), (1, 2), (2, 3), (3, 0)), ((0, 1), (1, 0), (2, 3), (3, 2)))
    """
    i = np.arange(length)
    partner = (shift - i) % length if is_reversed else (i + shift) % length
    return tuple((int(x), int(y)) for x, y in zip(i, partner, strict=True))


def pick_shift(link: Link, shift: int, is_reversed: bool) -> Link:
    """``link`` set by hand to ``shift`` in a direction: pairs and costs follow, confidence None.

    For a link the user overrides where the cost curve is ambiguous; it keeps its inputs,
    so it stays valid until the fits or cycles change.

    Parameters
    ----------
    link : Link
        The project's stored link.
    shift : int
        In [0, L), L = ``len(link.pairs)``.
    is_reversed : bool

    Returns
    -------
    Link
        ``costs`` those of the picked direction, ``confidence`` None, ``ambiguous`` False.

    Raises
    ------
    LinkError
        ``shift`` outside [0, L), or the other direction picked on a link that kept no
        costs for it.
    """
    length = len(link.pairs)
    if not 0 <= shift < length:
        raise LinkError(f"shift {shift} is outside the cycle of {length} frames")
    costs = link.costs_reversed if is_reversed else link.costs_forward
    if len(costs) != length:
        if is_reversed != link.reversed:
            raise LinkError("this link has no costs of the other direction: link the views again")
        costs = link.costs
    return replace(
        link,
        shift=shift,
        reversed=is_reversed,
        costs=tuple(costs),
        pairs=shift_pairs(length, shift, is_reversed),
        confidence=None,
        ambiguous=False,
    )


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

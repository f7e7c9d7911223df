"""Linking the motion cycles of two views so that they play in sync (report §4.1).

Each cycle is a sequence of fitted poses, (N, J, 4) quaternion arrays over the joints
both views share. A half cycle is first made full by mirroring it in time
(a -> ... -> b -> ... -> a, the ends not repeated); the two full cycles are resampled to
a common length L (slerp between neighbouring poses; the report assumed equal lengths);
then every cyclic shift s, in both directions, is scored by Eq. 7,

    C(s) = sum_i sum_joints d(A_i, B_(i+s) mod L),   d(q, q') = 1 - <q, q'>^2  (Eq. 8),

(the reversed direction pairs A_i with B_(s-i) mod L) in O(L^2), and the cheapest wins.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from herdstudio.core.errors import LinkError
from herdstudio.core.pose.kinematics import slerp
from herdstudio.core.project.model import CycleKind

T = TypeVar("T")


@dataclass(frozen=True, eq=False)
class LinkResult:
    """The best shift and direction, the cost of every shift and the frame pairs.

    ``costs`` are those of the chosen direction (``costs_forward``/``costs_reversed``
    both are kept for plotting); ``pairs[i] = (i, k)`` pairs frame i of the first
    resampled full cycle with frame k of the second; ``length`` is L.
    """

    shift: int
    reversed: bool
    costs: np.ndarray
    costs_forward: np.ndarray
    costs_reversed: np.ndarray
    pairs: tuple[tuple[int, int], ...]
    length: int


def mirror_half(frames: Sequence[T]) -> list[T]:
    """A half cycle a..b made full: a..b followed by the way back, ends not repeated."""
    frames = list(frames)
    return frames + frames[-2:0:-1]


def full_cycle(frames: Sequence[T], kind: CycleKind) -> list[T]:
    """The frames of a full cycle: mirrored when ``kind == "half"``, else unchanged."""
    if kind not in ("half", "full"):
        raise LinkError(f"unknown cycle kind {kind!r}: use 'half' or 'full'")
    return mirror_half(frames) if kind == "half" else list(frames)


def resample_positions(count: int, length: int) -> np.ndarray:
    """Where each of ``length`` evenly spaced samples falls in a closed cycle of ``count``."""
    return np.arange(length) * (count / length)


def resample_cycle(poses: np.ndarray, length: int) -> np.ndarray:
    """A closed cycle of poses (N, J, 4) resampled to (length, J, 4) by slerp."""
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


def pose_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(La, Lb) matrix of Eq. 8 summed over joints between every pose of a and of b."""
    dots = np.einsum("ijc,kjc->ikj", np.asarray(a, float), np.asarray(b, float))
    return (1.0 - dots**2).sum(axis=2)


def shift_costs(distances: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 7 for every shift: (forward, reversed) cost arrays from a square distance matrix."""
    length = len(distances)
    i = np.arange(length)
    shifts = np.arange(length)[:, None]
    forward = distances[i[None, :], (i[None, :] + shifts) % length].sum(axis=1)
    backward = distances[i[None, :], (shifts - i[None, :]) % length].sum(axis=1)
    return forward, backward


def link_cycles(
    poses_a: np.ndarray,
    poses_b: np.ndarray,
    *,
    kind_a: CycleKind = "full",
    kind_b: CycleKind = "full",
    length: int | None = None,
) -> LinkResult:
    """Align two cycles of poses (N, J, 4) over the same J joints (see the module doc).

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
    if len(poses_a) == 0 or len(poses_b) == 0:
        raise LinkError("a cycle to link is empty")
    full_a = np.asarray(full_cycle(list(poses_a), kind_a))
    full_b = np.asarray(full_cycle(list(poses_b), kind_b))
    length = length or max(len(full_a), len(full_b))
    a, b = resample_cycle(full_a, length), resample_cycle(full_b, length)
    forward, backward = shift_costs(pose_distances(a, b))
    best_f, best_b = int(np.argmin(forward)), int(np.argmin(backward))
    is_reversed = bool(backward[best_b] < forward[best_f] - 1e-12)
    shift = best_b if is_reversed else best_f
    i = np.arange(length)
    partner = (shift - i) % length if is_reversed else (i + shift) % length
    return LinkResult(
        shift=shift,
        reversed=is_reversed,
        costs=backward if is_reversed else forward,
        costs_forward=forward,
        costs_reversed=backward,
        pairs=tuple((int(x), int(y)) for x, y in zip(i, partner, strict=True)),
        length=length,
    )

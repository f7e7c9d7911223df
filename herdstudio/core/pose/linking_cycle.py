"""Cycles made comparable for linking: a half cycle made full, a closed cycle resampled.

Before two views' cycles can be aligned shift by shift they must be full cycles of one
common length L: a half cycle a..b is mirrored in time (the way back appended, ends not
repeated) and each cycle is resampled, poses by slerp and other values linearly, as a
closed loop (the last frame leads back to the first). ``linking`` and ``compose`` both
need this; it lives apart from the costs and the link itself.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypeVar

import numpy as np

from herdstudio.core.errors import LinkError
from herdstudio.core.pose.quaternions import slerp
from herdstudio.core.project.model import CycleKind

T = TypeVar("T")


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

"""The cost of every cyclic shift between two resampled cycles, its confidence and pairs.

Given two full cycles of one length L, ``pose_distances`` (Eq. 8) or ``position_distances``
(shared observables) give the frame-to-frame distance matrix, ``shift_costs`` sums it for
every shift in both directions (Eq. 7), ``link_confidence`` says how clearly the best shift
beats its rival, and ``shift_pairs`` / ``pick_shift`` turn a shift into frame pairs (the
latter for a link the user sets by hand). They sit apart from ``linking``, which picks the
method and what is compared, so that a shift can be scored or re-picked on its own.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from herdstudio.core.errors import LinkError
from herdstudio.core.project.model import Link

NEIGHBOURS_FROM = 6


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
    """``1 - best / rival`` in [0, 1] (see ``linking``); 0 when nothing tells them apart.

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

"""The snapshot graph's nodes before a search: the matrix checked, outliers, extremes.

Steps 1 and 2 of ``motion.order_cycle`` (report §2.2), apart so that a pinned order
(``order.pinned``) can score a hand-made cycle with the same checks and extremes.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from herdstudio.core.errors import OrderingError


def check_distances(distances: np.ndarray) -> np.ndarray:
    """The matrix as float64 if it is square, finite, non-negative and symmetric.

    Parameters
    ----------
    distances : (N, N) ndarray

    Returns
    -------
    (N, N) float64 ndarray
        Exactly symmetric (the mean of it and its transpose), zero diagonal.

    Raises
    ------
    OrderingError
        Naming what is wrong (and the first asymmetric pair).
    """
    d = np.asarray(distances)
    if d.ndim != 2 or d.shape[0] != d.shape[1]:
        raise OrderingError(f"the distance matrix must be square, got shape {d.shape}")
    if not np.issubdtype(d.dtype, np.number) or np.issubdtype(d.dtype, np.complexfloating):
        raise OrderingError(f"the distance matrix must hold real numbers, got {d.dtype}")
    d = d.astype(np.float64)
    if not np.isfinite(d).all():
        raise OrderingError("the distance matrix has NaN or infinite entries")
    if (d < 0).any():
        raise OrderingError("the distance matrix has negative entries")
    scale = max(float(np.abs(d).max()), 1e-300)
    if not np.allclose(d, d.T, rtol=1e-9, atol=1e-12 * scale):
        i, j = np.unravel_index(np.argmax(np.abs(d - d.T)), d.shape)
        raise OrderingError(
            f"the distance matrix is not symmetric (D[{i},{j}] = {d[i, j]:g} but "
            f"D[{j},{i}] = {d[j, i]:g})"
        )
    d = 0.5 * (d + d.T)
    np.fill_diagonal(d, 0.0)
    return d


def find_outliers(distances: np.ndarray, nodes: Sequence[int], *, c: float = 2.0) -> list[int]:
    """Nodes whose smallest distance to the other ``nodes`` exceeds mu + c * sigma of those.

    Parameters
    ----------
    distances : (N, N) float ndarray
    nodes : sequence of int
        The nodes considered (fewer than 3: none is an outlier).
    c : float
        The threshold's multiple of the standard deviation.

    Returns
    -------
    list of int
    """
    nodes = list(nodes)
    if len(nodes) < 3:
        return []
    sub = distances[np.ix_(nodes, nodes)] + np.diag(np.full(len(nodes), np.inf))
    nearest = sub.min(axis=1)
    threshold = nearest.mean() + c * nearest.std()
    return [v for v, d in zip(nodes, nearest, strict=True) if d > threshold]


def find_extremes(distances: np.ndarray, nodes: Sequence[int]) -> tuple[int, int]:
    """The two of ``nodes`` farthest apart (ties: the first pair in input order).

    Parameters
    ----------
    distances : (N, N) float ndarray
    nodes : sequence of int

    Returns
    -------
    (int, int)
        The smaller index first.
    """
    nodes = sorted(nodes)
    sub = distances[np.ix_(nodes, nodes)]
    i, j = np.unravel_index(int(np.argmax(sub)), sub.shape)
    return (nodes[min(i, j)], nodes[max(i, j)])

"""Planar layouts of the snapshot graph, for display: classical multidimensional scaling.

The graph panel places each snapshot so that on-screen distances follow the shape
distances as closely as a plane allows. Classical (Torgerson) MDS does that in closed
form and is deterministic, so the layout does not jump between redraws.
"""

from __future__ import annotations

import numpy as np

from herdstudio.core.errors import OrderingError


def classical_mds(distances: np.ndarray, *, dims: int = 2) -> np.ndarray:
    """Coordinates whose Euclidean distances best match ``distances`` (Torgerson MDS).

    Parameters
    ----------
    distances : (N, N) ndarray of float
        Symmetric, finite, non-negative, zero diagonal.
    dims : int, optional
        Number of output dimensions.

    Returns
    -------
    coords : (N, dims) ndarray of float64
        Centred at the origin, axes sorted by decreasing spread; each axis's sign is
        fixed so that its largest-magnitude coordinate is positive (a stable picture).
        Axes the data does not span (fewer points than ``dims + 1``, or a degenerate
        matrix) are zero.

    Raises
    ------
    OrderingError
        If the matrix is not square, symmetric and finite.

    Examples
    --------
    >>> d = np.array([[0.0, 3.0, 5.0], [3.0, 0.0, 4.0], [5.0, 4.0, 0.0]])
    >>> x = classical_mds(d)
    >>> bool(np.allclose(np.linalg.norm(x[0] - x[2]), 5.0))
    True
    """
    d = np.asarray(distances, dtype=np.float64)
    if d.ndim != 2 or d.shape[0] != d.shape[1]:
        raise OrderingError(f"distance matrix must be square, got shape {d.shape}")
    if not np.all(np.isfinite(d)):
        raise OrderingError("distance matrix holds NaN or infinite values")
    if not np.allclose(d, d.T, rtol=1e-6, atol=1e-9):
        raise OrderingError("distance matrix is not symmetric")
    n = d.shape[0]
    coords = np.zeros((n, dims))
    if n < 2:
        return coords
    centring = np.eye(n) - 1.0 / n
    gram = -0.5 * centring @ (d**2) @ centring
    values, vectors = np.linalg.eigh((gram + gram.T) / 2)
    top = np.argsort(values)[::-1][:dims]
    scale = max(float(values.max()), 0.0)
    for axis, k in enumerate(top):
        if values[k] <= 1e-12 * max(scale, 1e-300):
            break
        column = vectors[:, k] * np.sqrt(values[k])
        if column[np.argmax(np.abs(column))] < 0:
            column = -column
        coords[:, axis] = column
    return coords


def separate_nodes(coords: np.ndarray, *, min_gap: float, iterations: int = 300) -> np.ndarray:
    """``coords`` scaled to fit [-1, 1] and nudged apart until no two are closer than ``min_gap``.

    MDS puts near-identical snapshots on top of each other (their thumbnails then hide one
    another); a small, deterministic repulsion step pushes every too-close pair apart along
    the line joining them (coincident points along a fixed per-pair direction), so the
    picture stays the MDS one where nodes do not collide.

    Parameters
    ----------
    coords : (N, 2) or (N, D) float ndarray
        The MDS layout; only the first two columns are used.
    min_gap : float
        In the units of the fitted layout (its span is 2).
    iterations : int
        The most repulsion rounds.

    Returns
    -------
    (N, 2) float64 ndarray
    """
    xy = np.array(coords, dtype=np.float64)[:, :2]
    n = len(xy)
    if n < 2:
        return xy
    xy = _fitted(xy)
    angles = np.arange(n * n, dtype=np.float64).reshape(n, n) * 2.399963  # golden angle
    fallback = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    fallback = fallback - np.transpose(fallback, (1, 0, 2))  # antisymmetric directions
    for _ in range(iterations):
        delta = xy[:, None, :] - xy[None, :, :]
        dist = np.linalg.norm(delta, axis=-1)
        np.fill_diagonal(dist, np.inf)
        if dist.min() >= min_gap * 0.999:
            break
        direction = np.where(
            (dist > 1e-9)[..., None], delta / np.maximum(dist, 1e-9)[..., None], fallback
        )
        push = np.maximum(min_gap - dist, 0.0)
        xy = _fitted(xy + 0.5 * (direction * push[..., None]).sum(axis=1))
    return xy


def _fitted(xy: np.ndarray) -> np.ndarray:
    """Centred and scaled so the largest coordinate magnitude is 1."""
    xy = xy - (xy.max(axis=0) + xy.min(axis=0)) / 2
    span = float(np.abs(xy).max())
    return xy / span if span > 0 else xy

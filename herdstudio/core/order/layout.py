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

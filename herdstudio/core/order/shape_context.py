"""Shape-context descriptors and the snapshot distance matrix (report §2.1.1, Eq. 1).

Each snapshot is ``n`` contour points (``contours.sample_contour``); each point gets a
log-polar histogram of where the other points lie (Belongie, Malik & Puzicha 2002):
``n_radial`` x ``n_angular`` bins (5 x 12), radii relative to the mean pairwise point
distance (scale invariant), bin edges log-spaced from 1/8 to 2 with everything closer
than 1/8 in the innermost bin and points beyond 2 left out (as Belongie's
``sc_compute.m``), each bin holding the share of the other ``n - 1`` points. Angles
are absolute (a herd shares one orientation) unless ``rotation_invariant``, where they
are measured from the contour's tangent at the point.

Eq. 1 is used exactly: ``D(k, l) = mean_i min_j c(f_i, h_j) + mean_j min_i c(f_i, h_j)``
with ``c`` the Euclidean distance between histograms (default), the chi-square
statistic ``0.5 * sum (f - h)^2 / (f + h)``, or the Hellinger distance (Euclidean
between square-root histograms, which bounds chi-square: chi2 <= H^2 <= 2 chi2, at the
speed of the Euclidean cost). All three scale linearly with the histograms, so
Eq. 1 runs on the integer bin counts and is scaled at the end.

Speed: descriptors are computed once per snapshot; the point-to-point costs of many
snapshot pairs at once come from one matrix product (``|f|^2 + |h|^2 - 2 f.h`` as a
single GEMM on augmented vectors), so no Python loop runs per point pair. Pairs are
processed in blocks of bounded size on a thread pool (BLAS and numpy's reductions
release the GIL), which bounds memory at any N and uses every core; BLAS runs one thread
per worker meanwhile (its own threads on top of the pool's oversubscribe the cores). For the
Euclidean cost the GEMM runs in float32 on integer counts, where it is exact.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
from threadpoolctl import ThreadpoolController

from herdstudio.core.cut.contours import sample_contour
from herdstudio.core.order.pairwise import Block, blocks, opencv_matrix, run_blocks
from herdstudio.core.order.point_costs import COSTS, chi_square_costs
from herdstudio.core.project.model import Progress

METHODS = ("herdstudio", "opencv")
DEFAULT_COST = "hellinger"
"""Chosen by a held-out protocol (benchmarks/bench_ordering_defaults.py, RESULTS.md):
Euclidean between square-root histograms beat the plain Euclidean cost on the tuning
shapes and walking windows, and held up on the sequences kept aside."""
BLOCK_POINTS = 1024
"""Contour points per side of one block of the pairwise cost matrix (8 MB in float64)."""


R_INNER, R_OUTER = 1 / 8, 2.0
"""Radii of the innermost and outermost bin edges, relative to the mean point distance."""

MAX_POINTS = 2000
"""Most contour points per snapshot: keeps the integer GEMM below exact float32 range."""


def shape_context_counts(
    points_xy: np.ndarray,
    *,
    n_radial: int = 5,
    n_angular: int = 12,
    r_inner: float = R_INNER,
    r_outer: float = R_OUTER,
    rotation_invariant: bool = False,
    workers: int = 1,
) -> np.ndarray:
    """Log-polar shape-context bin counts of one or many point sets.

    ``points_xy`` is (n, 2) or (N, n, 2); the result is int32 (n, n_radial * n_angular)
    or (N, n, n_radial * n_angular): how many of the other ``n - 1`` points fall in each
    bin (bin index = radial * n_angular + angular, radial 0 innermost). Chunks of 16
    point sets run on ``workers`` threads.

    Parameters
    ----------
    points_xy : (n, 2) or (N, n, 2) float ndarray
        One or many point sets.
    n_radial, n_angular : int
        Log-polar bins.
    r_inner, r_outer : float
        Innermost and outermost bin edges, relative to the mean point distance.
    rotation_invariant : bool
        Angles from each point's tangent instead of absolute.
    workers : int
        Threads.

    Returns
    -------
    (n, d) or (N, n, d) int32 ndarray
        ``d = n_radial * n_angular`` bin counts per point.
    """
    points = np.asarray(points_xy, dtype=np.float64)
    single = points.ndim == 2
    if single:
        points = points[None]
    options = (n_radial, n_angular, r_inner, r_outer, rotation_invariant)
    bins = n_radial * n_angular
    parts = [points[s : s + 16] for s in range(0, len(points), 16)]
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        chunks = list(pool.map(lambda part: _counts(part, *options), parts))
    counts = np.concatenate(chunks) if chunks else np.zeros((0, points.shape[1], bins), np.int32)
    return counts[0] if single else counts


def shape_contexts(points_xy: np.ndarray, **options: Any) -> np.ndarray:
    """Normalized shape contexts: ``shape_context_counts / (n - 1)``, float64.

    Each histogram holds the share of the other points in each bin (it sums to 1 minus
    the share beyond the outer radius). Options as ``shape_context_counts``.

    Parameters
    ----------
    points_xy : (n, 2) or (N, n, 2) float ndarray
        One or many point sets.
    **options
        As ``shape_context_counts``.

    Returns
    -------
    (n, d) or (N, n, d) float64 ndarray
        The histograms.
    """
    counts = shape_context_counts(points_xy, **options)
    return counts / (counts.shape[-2] - 1)


def _counts(
    points: np.ndarray,
    n_radial: int,
    n_angular: int,
    r_inner: float,
    r_outer: float,
    rotation_invariant: bool,
) -> np.ndarray:
    """``shape_context_counts`` of a (N, n, 2) chunk (bounded memory: N * n * n temporaries)."""
    count, n, _ = points.shape
    x, y = points[..., 0], points[..., 1]
    dx = x[:, None, :] - x[:, :, None]  # [s, i, j] = x_j - x_i
    dy = y[:, None, :] - y[:, :, None]
    radius = np.multiply(dx, dx)  # sqrt(dx^2 + dy^2) in place (fewer temporaries)
    radius += dy * dy
    np.sqrt(radius, out=radius)
    mean = radius.sum(axis=(1, 2)) / (n * (n - 1))
    scale = np.maximum(mean, np.finfo(float).tiny)[:, None, None]
    edges = np.logspace(np.log10(r_inner), np.log10(r_outer), n_radial)
    ring = np.zeros(radius.shape, dtype=np.int32)  # 0: inside r_inner ... n_radial: outside
    for edge in edges:
        ring += radius >= edge * scale
    angle = np.arctan2(dy, dx, out=dx)
    if rotation_invariant:
        tangent = np.roll(points, -1, axis=1) - np.roll(points, 1, axis=1)
        angle = np.mod(angle - np.arctan2(tangent[..., 1], tangent[..., 0])[:, :, None], 2 * np.pi)
    else:
        angle += np.pi  # bins keep their edges at multiples of 2 pi / n_angular
    sector = (angle * (n_angular / (2 * np.pi))).astype(np.int32)
    np.minimum(sector, n_angular - 1, out=sector)
    inside = ring < n_radial
    inside[:, np.arange(n), np.arange(n)] = False
    bins = n_radial * n_angular
    flat = ring * n_angular + sector
    flat += (np.arange(count * n, dtype=np.int32) * bins).reshape(count, n, 1)
    counts = np.bincount(flat[inside], minlength=count * n * bins)
    return counts.reshape(count, n, bins).astype(np.int32)


def _augmented(values: np.ndarray, dtype: type) -> tuple[np.ndarray, np.ndarray]:
    """``[v, |v|^2, 1]`` and ``[-2v, 1, |v|^2]`` per point: their dot is ``|v - v'|^2``.

    For integer counts below ``MAX_POINTS`` every product and partial sum of the GEMM
    is an integer below 2^24, so float32 computes it exactly.
    """
    squares = (values * values).sum(axis=2, keepdims=True)
    ones = np.ones_like(squares)
    left = np.concatenate([values, squares, ones], axis=2).astype(dtype)
    right = np.concatenate([-2 * values, ones, squares], axis=2).astype(dtype)
    return left, right


def _euclidean_terms(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Eq. 1 (Euclidean) for every pair of two blocks of augmented vectors -> (A, B).

    One GEMM gives the squared distances of all point pairs (exact integers for
    counts in float32); the nearest-neighbour minima are taken on them, then
    square-rooted in float64. Square-root counts (Hellinger) differ by at least
    ``1 / (4 (k + 1))`` squared where they differ, so rounding residue below 1e-6 is 0.
    """
    na, n, e = left.shape
    nb = right.shape[0]
    squared = (left.reshape(na * n, e) @ right.reshape(nb * n, e).T).reshape(na, n, nb, n)
    row = _rooted(squared.min(axis=3))  # (na, n, nb)
    col = _rooted(squared.min(axis=1))  # (na, nb, n)
    return row.mean(axis=1) + col.mean(axis=2)


def _rooted(squared: np.ndarray) -> np.ndarray:
    """The square roots of nearest squared distances, rounding residue below 1e-6 as 0.

    Zeroing small values commutes with the minimum (it keeps their order), so it runs on
    the minima, not on the whole block.
    """
    squared = np.where(squared < 1e-6, 0, squared).astype(np.float64, copy=False)
    return np.sqrt(squared, out=squared)


def _chi_square_terms(fa: np.ndarray, fb: np.ndarray) -> np.ndarray:
    """Eq. 1 with the chi-square point cost (on counts) for every pair of two blocks."""
    na, n, d = fa.shape
    nb = fb.shape[0]
    costs = chi_square_costs(fa.reshape(na * n, d), fb.reshape(nb * n, d))
    costs = costs.reshape(na, n, nb, n)
    return costs.min(axis=3).mean(axis=1) + costs.min(axis=1).mean(axis=2)


def counts_matrix(
    counts: np.ndarray,
    *,
    cost: str = DEFAULT_COST,
    workers: int | None = None,
    block_points: int = BLOCK_POINTS,
    progress: Progress | None = None,
) -> np.ndarray:
    """The symmetric (N, N) Eq. 1 matrix of N snapshots' shape-context counts (N, n, d).

    Distances are between the normalized histograms ``counts / (n - 1)``; both point
    costs scale linearly, so Eq. 1 runs on the integer counts and is divided at the end.

    Parameters
    ----------
    counts : (N, n, d) int ndarray
        ``shape_context_counts`` of N snapshots (n <= ``MAX_POINTS``).
    cost : {"euclidean", "chi-square", "hellinger"}
        The point cost.
    workers : int, optional
        Threads (default: the CPU count).
    block_points : int
        Contour points per side of one block of the pairwise cost matrix.
    progress : callable ``(done, total) -> None``, optional
        Pairs done; may raise ``Cancelled``.

    Returns
    -------
    (N, N) float64 ndarray
        Symmetric, zero diagonal.

    Raises
    ------
    ValueError
        An unknown cost, or more than ``MAX_POINTS`` points.
    """
    if cost not in COSTS:
        raise ValueError(f"unknown shape cost {cost!r}; use one of {COSTS}")
    count, n, _ = counts.shape
    scale = n - 1 if cost != "hellinger" else np.sqrt(n - 1)
    if n > MAX_POINTS:
        raise ValueError(f"at most {MAX_POINTS} contour points are supported, got {n}")
    matrix = np.zeros((count, count))
    size = max(1, block_points // n)
    if cost == "euclidean":
        left, right = _augmented(counts.astype(np.int64), np.float32)
    elif cost == "hellinger":  # Euclidean on square-root histograms, in float64
        left, right = _augmented(np.sqrt(counts.astype(np.float64)), np.float64)
    else:
        values = counts.astype(np.float64)

    def work(block: Block) -> np.ndarray:
        i0, i1, j0, j1 = block
        if cost == "chi-square":
            return _chi_square_terms(values[i0:i1], values[j0:j1])
        return _euclidean_terms(left[i0:i1], right[j0:j1])

    def store(block: Block, terms: np.ndarray) -> None:
        i0, i1, j0, j1 = block
        matrix[i0:i1, j0:j1] = terms
        matrix[j0:j1, i0:i1] = terms.T

    total = count * (count - 1) // 2
    workers = workers or os.cpu_count() or 1
    with _blas().limit(limits=1, user_api="blas"):  # one BLAS thread per worker
        run_blocks(
            blocks(count, size), work, store, workers=workers, progress=progress, total=total
        )
    np.fill_diagonal(matrix, 0.0)
    return (matrix + matrix.T) / (2.0 * scale)


@functools.cache
def _blas() -> ThreadpoolController:
    """The process's BLAS libraries, found once (``threadpool_limits`` looks each time, 1-15 ms)."""
    return ThreadpoolController()


def _snapshot_points(
    masks: Sequence[np.ndarray],
    names: Sequence[str],
    n_points: int,
    workers: int,
    describe: Callable[[np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """Every mask's sampled contour (N, n_points, 2), or ``describe`` of it, on ``workers``
    threads (OpenCV's contour functions release the GIL) in chunks of masks, so that a
    chunk's histograms follow its contours while they are in the cache; the first failing
    mask in order raises."""
    size = max(1, min(16, -(-len(masks) // (2 * workers))))

    def chunk(start: int) -> np.ndarray:
        part = zip(masks[start : start + size], names[start : start + size], strict=True)
        points = np.array([sample_contour(m, n_points, name=name).points_xy for m, name in part])
        points = points.reshape(-1, n_points, 2)
        return points if describe is None else describe(points)

    with ThreadPoolExecutor(max_workers=workers) as pool:
        parts = list(pool.map(chunk, range(0, len(masks), size)))
    return np.concatenate(parts) if parts else np.zeros((0, n_points, 2))


def distance_matrix(
    masks: Sequence[np.ndarray],
    *,
    n_points: int = 100,
    method: str = "herdstudio",
    cost: str = DEFAULT_COST,
    rotation_invariant: bool = False,
    n_radial: int = 5,
    n_angular: int = 12,
    names: Sequence[str] | None = None,
    workers: int | None = None,
    progress: Progress | None = None,
) -> np.ndarray:
    """The (N, N) shape-distance matrix of N masks (Eq. 1), symmetric with zero diagonal.

    ``method="herdstudio"`` is this module's shape contexts and Eq. 1 with ``cost``;
    ``method="opencv"`` runs OpenCV's ShapeContextDistanceExtractor (its defaults, with
    Hungarian matching and a thin-plate-spline) on the same sampled points. ``names``
    label the masks in messages and warnings. Raises ``MaskError`` for an empty or too
    small mask and ``OrderingError`` where OpenCV fails.

    Parameters
    ----------
    masks : sequence of (H, W) bool ndarray
        The silhouettes, any sizes (shape contexts are scale-invariant).
    n_points : int
        Contour points sampled per mask.
    method : {"herdstudio", "opencv"}
        Whose shape contexts and matching.
    cost : {"euclidean", "chi-square", "hellinger"}
        The per-point histogram cost of Eq. 1.
    rotation_invariant : bool
        Measure angles relative to each point's tangent.
    n_radial, n_angular : int
        Log-polar histogram bins.
    names : sequence of str, optional
        Labels of the masks in messages.
    workers : int, optional
        Threads (default: the CPU count).
    progress : callable ``(done, total) -> None``, optional
        May raise ``Cancelled``.

    Returns
    -------
    (N, N) float64 ndarray
        Symmetric, zero diagonal, non-negative.

    Raises
    ------
    MaskError
        An empty or too small mask.
    OrderingError
        Where OpenCV's extractor fails.
    """
    if method not in METHODS:
        raise ValueError(f"unknown shape method {method!r}; use one of {METHODS}")
    names = list(names) if names is not None else [f"mask {i}" for i in range(len(masks))]
    workers = workers or os.cpu_count() or 1
    if method == "opencv":
        return opencv_matrix(
            _snapshot_points(masks, names, n_points, workers),
            rotation_invariant=rotation_invariant,
            workers=workers,
            names=names,
            progress=progress,
        )
    options = (n_radial, n_angular, R_INNER, R_OUTER, rotation_invariant)
    counts = _snapshot_points(masks, names, n_points, workers, lambda p: _counts(p, *options))
    return counts_matrix(counts, cost=cost, workers=workers, progress=progress)

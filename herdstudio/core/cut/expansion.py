"""Multi-label graph cut by alpha-expansion (Boykov, Veksler, Zabih 2001) on a pixel grid.

The energy is a per-pixel, per-label cost (``costs[label, y, x]``) plus a Potts term:
``weight`` between two neighbouring pixels with different labels. ``pair_weights`` gives
GrabCut's contrast-sensitive weights (8-connected, ``gamma * exp(-beta |dI|^2) / dist``),
so label borders follow the photo's edges. Each expansion move is one max-flow
(PyMaxflow) on the label's ``window`` only: a label barred outside its box (cost
``BARRED``) cannot gain a pixel elsewhere, so its move needs no more of the grid.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import maxflow
import numpy as np

from herdstudio.core.project.model import Progress

BARRED = 1e6
"""The cost of a label where it may not go (a hard constraint)."""
GAMMA = 50.0
"""Weight of the contrast term, as GrabCut's."""

Window = tuple[int, int, int, int]  # y0, y1, x0, x1 (working pixels)


@dataclass(frozen=True)
class Pair:
    """One neighbour direction: pixel (y, x) and its neighbour (y + dy, x + dx).

    Attributes
    ----------
    dy, dx : int
        The offset to the neighbour.
    weight : (H, W) float32 ndarray
        ``weight[y, x]`` is the Potts weight between (y, x) and its neighbour (0 where
        the neighbour is outside the grid).
    """

    dy: int
    dx: int
    weight: np.ndarray


def pair_weights(pixels: np.ndarray, *, gamma: float = GAMMA) -> list[Pair]:
    """GrabCut's contrast-sensitive Potts weights between 8-neighbours of ``pixels``.

    Parameters
    ----------
    pixels : (H, W, C) ndarray
        The working image (any numeric dtype; differences are taken in its units).
    gamma : float
        The weight of two identical neighbours one pixel apart.

    Returns
    -------
    list of Pair
        Four pairs, for the offsets (0, 1), (1, 0), (1, 1) and (1, -1); ``beta`` is
        1 / (2 mean |dI|^2) over all of them.
    """
    lab = pixels.astype(np.float32)
    h, w = lab.shape[:2]
    offsets = ((0, 1), (1, 0), (1, 1), (1, -1))
    diffs = []
    for dy, dx in offsets:
        d = np.zeros((h, w), np.float32)
        p, q = _slices(lab.shape, dy, dx)
        d[p] = ((lab[p] - lab[q]) ** 2).sum(axis=2)
        diffs.append((dy, dx, d, p))
    total = sum(float(d[s].sum()) for _, _, d, s in diffs)
    count = sum(d[s].size for _, _, d, s in diffs)
    beta = 1.0 / (2.0 * max(total / max(1, count), 1e-6))
    pairs = []
    for dy, dx, d, inside in diffs:
        weight = np.zeros((h, w), np.float32)
        weight[inside] = gamma / np.hypot(dy, dx) * np.exp(-beta * d[inside])
        pairs.append(Pair(dy, dx, weight))
    return pairs


def _slices(shape: tuple[int, ...], dy: int, dx: int) -> tuple[tuple[slice, slice], ...]:
    """The slices of the pixels p whose neighbour q = p + (dy, dx) is inside, and of q."""
    h, w = shape[:2]
    ys, yq = slice(0, h - dy), slice(dy, h)
    xs, xq = (slice(0, w - dx), slice(dx, w)) if dx >= 0 else (slice(-dx, w), slice(0, w + dx))
    return (ys, xs), (yq, xq)


def expand(
    labels: np.ndarray, costs: np.ndarray, alpha: int, pairs: Sequence[Pair], window: Window
):
    """One expansion move of ``alpha`` inside ``window``, updating ``labels`` in place.

    Only pairs inside the window are counted, so the move is exact when ``alpha`` is
    ``BARRED`` on the window's outer ring (those pixels cannot change).

    Parameters
    ----------
    labels : (H, W) int ndarray
        The current labelling; changed in place.
    costs : (L, H, W) float ndarray
        ``costs[label, y, x]``.
    alpha : int
        The label to expand.
    pairs : sequence of Pair
        As from ``pair_weights``.
    window : (y0, y1, x0, x1) tuple of int
        The part of the grid the move may change.

    Returns
    -------
    int
        The number of pixels that changed to ``alpha``.
    """
    y0, y1, x0, x1 = window
    cur = labels[y0:y1, x0:x1]
    rows, cols = np.indices(cur.shape)
    keep = costs[cur, rows + y0, cols + x0].astype(np.float64)
    delta = costs[alpha, y0:y1, x0:x1].astype(np.float64) - keep
    graph = maxflow.Graph[float]()
    nodes = graph.add_grid_nodes(cur.shape)
    for pair in pairs:
        weight = pair.weight[y0:y1, x0:x1].astype(np.float64)
        (ys, xs), (qy, qx) = _slices(cur.shape, pair.dy, pair.dx)
        lp, lq, wp = cur[ys, xs], cur[qy, qx], weight[ys, xs]
        e00 = wp * (lp != lq)
        e01 = wp * (lp != alpha)
        e10 = wp * (lq != alpha)
        delta[ys, xs] += e10 - e00
        delta[qy, qx] -= e10
        capacity = np.zeros(cur.shape)
        capacity[ys, xs] = np.maximum(e01 + e10 - e00, 0.0)
        structure = np.zeros((3, 3))
        structure[1 + pair.dy, 1 + pair.dx] = 1
        graph.add_grid_edges(nodes, weights=capacity, structure=structure, symmetric=False)
    graph.add_grid_tedges(nodes, np.maximum(delta, 0.0), np.maximum(-delta, 0.0))
    graph.maxflow()
    take = graph.get_grid_segments(nodes) & (cur != alpha)
    cur[take] = alpha
    return int(np.count_nonzero(take))


def alpha_expansion(
    labels: np.ndarray,
    costs: np.ndarray,
    pairs: Sequence[Pair],
    windows: Sequence[Window | None],
    *,
    cycles: int = 2,
    progress: Progress | None = None,
) -> np.ndarray:
    """Expansion moves of every label with a window, cycled until nothing changes or ``cycles``.

    Parameters
    ----------
    labels, costs, pairs
        As for ``expand``; ``labels`` is not modified.
    windows : sequence of (y0, y1, x0, x1) tuple of int or None
        One per label; None: the label is never expanded.
    cycles : int
        At most this many passes over the labels.
    progress : callable, optional
        ``progress(done, total)`` after each move, ``total`` = ``cycles`` x the labels
        with a window (an early stop leaves it short of ``total``).

    Returns
    -------
    (H, W) ndarray
        The new labelling, of ``labels``'s dtype.
    """
    labels = labels.copy()
    moves = [i for i, w in enumerate(windows) if w is not None]
    for cycle in range(cycles):
        changed = 0
        for done, alpha in enumerate(moves):
            changed += expand(labels, costs, alpha, pairs, windows[alpha])
            if progress is not None:
                progress(cycle * len(moves) + done + 1, cycles * len(moves))
        if not changed:
            break
    return labels


def energy(labels: np.ndarray, costs: np.ndarray, pairs: Sequence[Pair]) -> float:
    """The energy of a labelling (for tests: every move lowers it or keeps it).

    Parameters
    ----------
    labels, costs, pairs
        As for ``expand``.

    Returns
    -------
    float
        The summed costs plus the weights of the pairs labelled differently.
    """
    rows, cols = np.indices(labels.shape)
    total = float(costs[labels, rows, cols].astype(np.float64).sum())
    for pair in pairs:
        (ys, xs), (qy, qx) = _slices(labels.shape, pair.dy, pair.dx)
        total += float((pair.weight[ys, xs] * (labels[ys, xs] != labels[qy, qx])).sum())
    return total

"""The snapshot graph as the candidate-list search sees it (``path.moves``, ``path.sparse``).

``Graph`` holds what every neighbourhood of one search reuses: the distances raveled for
fast gathers, each node's candidate list (its nearest neighbours) and the nodes that
must stay on the path; ``carried_sums`` updates each node's summed distance to the path
from one path to the next.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from herdstudio.core.order.path.search import Problem


def neighbour_lists(distances: np.ndarray, k: int) -> np.ndarray:
    """The (N, k) nearest other nodes of every node, nearest first (k capped at N - 1).

    Parameters
    ----------
    distances : (N, N) float ndarray
        The normalized matrix.
    k : int
        Candidate-list length.

    Returns
    -------
    (N, k) intp ndarray
        Row v: v's nearest other nodes, nearest first.
    """
    n = len(distances)
    k = max(1, min(k, n - 1))
    masked = distances.copy()
    np.fill_diagonal(masked, np.inf)
    nearest = np.argpartition(masked, k - 1, axis=1)[:, :k]
    order = np.argsort(np.take_along_axis(masked, nearest, axis=1), axis=1, kind="stable")
    return np.take_along_axis(nearest, order, axis=1)


def carried_sums(d: np.ndarray, r: np.ndarray, old: list[int], new: list[int]) -> np.ndarray:
    """``r`` (each node's summed distance to the path) of ``new``, from that of ``old``.

    ``d`` is symmetric, so the rows of the nodes that came and went are summed (one
    contiguous read each) rather than their columns: the same numbers, added in the
    same order.

    Parameters
    ----------
    d : (N, N) float ndarray
        The normalized (symmetric) matrix.
    r : (N,) float ndarray
        ``r[v]`` = the summed distance from v to ``old``'s nodes.
    old, new : list of int
        The two paths.

    Returns
    -------
    (N,) float ndarray
        ``r`` of ``new`` (``r`` itself when the node sets are the same).
    """
    on, was = np.zeros(len(r), dtype=bool), np.zeros(len(r), dtype=bool)
    on[new], was[old] = True, True
    added, gone = nonzero(on & ~was), nonzero(was & ~on)
    if len(added) == 0 and len(gone) == 0:
        return r
    return r + d[added].sum(axis=0) - d[gone].sum(axis=0)


@dataclass(frozen=True, slots=True)
class Graph:
    """A problem with what every neighbourhood reuses: the flat matrix, candidate lists.

    Attributes
    ----------
    problem : Problem
    flat : (N * N,) float ndarray
        The distances raveled: ``d[a, b]`` is ``flat[a * N + b]``, gathered some 5x faster.
    nn : (N, k) int ndarray
        Each node's nearest other nodes (``neighbour_lists``).
    keep : (N,) bool ndarray
        Nodes that must stay on the path (extremes, pins).
    """

    problem: Problem
    flat: np.ndarray
    """The distances raveled: ``d[a, b]`` is ``flat[a * N + b]``, gathered some 5x faster."""
    nn: np.ndarray
    keep: np.ndarray
    """Nodes that must stay on the path (extremes, pins)."""

    @classmethod
    def of(cls, problem: Problem, k: int) -> Graph:
        """The graph of a problem with ``k`` candidates per node."""
        keep = np.zeros(problem.size, dtype=bool)
        keep[list(problem.extremes) + list(problem.pinned)] = True
        d = problem.distances
        return cls(problem, np.ascontiguousarray(d).ravel(), neighbour_lists(d, k), keep)


def nonzero(mask: np.ndarray) -> np.ndarray:
    """``np.flatnonzero`` without its wrappers (it runs a dozen times per descent step).

    Parameters
    ----------
    mask : bool ndarray
        Any shape.

    Returns
    -------
    (M,) intp ndarray
        Flat indices of the True entries, ascending.
    """
    return mask.ravel().nonzero()[0]

"""The report's random search and Xu et al.'s annealing (report §2.2.2, Appendix A).

- ``random_search``: each sample picks a length L uniformly in [2 (3 for a full cycle),
  N], then L - 2 of the other nodes uniformly, in random order. The report fixes start
  and stop; for a full cycle that would make the two extremes neighbours, so the second
  extreme takes a random place in the cycle instead.
- ``annealing_xu``: Xu et al.'s Algorithm 1 as published (T0 = 50000, K = 500, factor
  0.992, limit 0.01: 1921 temperatures x 500 = 960,500 random paths), each new path
  drawn as in ``random_search``, with the acceptance test the right way round (a worse
  path is accepted with probability exp(-dC / T)), keeping the best path seen. Its
  candidates do not depend on the current path, so they are costed in batches.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from herdstudio.core.order.path.cost import min_length
from herdstudio.core.order.path.search import Problem, SearchResult
from herdstudio.core.project.model import Progress

BATCH = 8192
"""Random paths costed per numpy batch."""

XU_SCHEDULE = {"t0": 50_000.0, "k": 500, "factor": 0.992, "limit": 0.01}
"""Xu et al. 2008, Appendix A."""


def sample_paths(
    problem: Problem, rng: np.random.Generator, count: int
) -> tuple[np.ndarray, np.ndarray]:
    """``count`` random paths as in Appendix A, padded to (count, m), and their lengths.

    Pinned nodes are always drawn, and placed in pinned order, so that most samples
    are valid (``Problem.costs`` rules out the rest).

    Parameters
    ----------
    problem : Problem
        The normalized matrix, kind, extremes and pins.
    rng : numpy.random.Generator
        Draws the paths.
    count : int
        Paths drawn.

    Returns
    -------
    ((count, m) intp ndarray, (count,) int ndarray)
        The padded paths and their lengths.
    """
    e1, e2 = problem.extremes
    size = problem.size
    inner = np.array([v for v in range(size) if v not in (e1, e2)], dtype=np.intp)
    pins = [v for v in problem.pinned if v not in (e1, e2)]
    is_pin = np.isin(inner, pins)
    shortest = max(min_length(problem.kind), 2 + len(pins))
    lengths = rng.integers(shortest, size + 1, size=count)
    k = lengths - 2
    keys = rng.random((count, len(inner))) - 2.0 * is_pin[None, :]
    chosen = np.argsort(keys, axis=1)  # pins first, then a uniform random subset
    shuffle = rng.random((count, len(inner)))
    shuffle[np.arange(len(inner))[None, :] >= k[:, None]] = np.inf
    order = np.take_along_axis(chosen, np.argsort(shuffle, axis=1), axis=1)
    middle = inner[order]
    if pins:
        slots = np.isin(middle, pins) & (np.arange(len(inner))[None, :] < k[:, None])
        middle[slots] = np.tile(_pin_order(problem, pins), count)
    rows = np.arange(count)
    paths = np.empty((count, size), dtype=np.intp)
    paths[:, 0] = e1
    if problem.kind == "half":
        paths[:, 1:-1] = middle
        paths[:, -1] = e2
        paths[rows, k + 1] = e2
        return paths, lengths
    slot = 1 + np.floor(rng.random(count) * (k + 1)).astype(np.intp)  # e2's place
    cols = np.arange(1, size)[None, :]
    source = np.where(cols < slot[:, None], cols - 1, cols - 2)
    source = np.clip(source, 0, len(inner) - 1)
    paths[:, 1:] = np.take_along_axis(middle, source, axis=1)
    paths[rows, slot] = e2
    return paths, lengths


def _pin_order(problem: Problem, pins: Sequence[int]) -> list[int]:
    """The pinned inner nodes in the order they must appear after e1."""
    pinned = list(problem.pinned)
    e1, e2 = problem.extremes
    if problem.kind == "half":
        reverse = (e1 in pinned and pinned.index(e1) == len(pinned) - 1) or (
            e2 in pinned and pinned.index(e2) == 0
        )
        return list(pins)[::-1] if reverse else list(pins)
    if e1 in pinned:
        start = pinned.index(e1)
        pinned = pinned[start:] + pinned[:start]
    return [v for v in pinned if v in pins]


def _best_of_batch(
    paths: np.ndarray,
    lengths: np.ndarray,
    costs: np.ndarray,
    best_cost: float,
    best_path: tuple[int, ...] | None,
) -> tuple[float, tuple[int, ...] | None]:
    """The best (cost, path) so far after a batch of costed random paths (ties: the earlier)."""
    index = int(np.argmin(costs))
    if costs[index] < best_cost:
        return float(costs[index]), tuple(int(v) for v in paths[index, : lengths[index]])
    return best_cost, best_path


def random_search(
    problem: Problem,
    *,
    rng: np.random.Generator,
    evaluations: int,
    progress: Progress | None = None,
) -> SearchResult:
    """The best of ``evaluations`` random paths (the report's method).

    Parameters
    ----------
    problem : Problem
        The normalized matrix, kind, extremes and pins.
    rng : numpy.random.Generator
        Draws the paths.
    evaluations : int
        Paths drawn.
    progress : callable ``(done, total) -> None``, optional
        After each batch; may raise ``Cancelled``.

    Returns
    -------
    SearchResult
        The best path drawn, its cost and the paths drawn.

    Raises
    ------
    ValueError
        No path drawn satisfies the pins.
    """
    best_cost, best_path, done = np.inf, None, 0
    while done < evaluations:
        count = min(BATCH, evaluations - done)
        paths, lengths = sample_paths(problem, rng, count)
        costs = problem.costs(paths, lengths)
        best_cost, best_path = _best_of_batch(paths, lengths, costs, best_cost, best_path)
        done += count
        if progress is not None:
            progress(done, evaluations)
    if best_path is None:
        raise ValueError("no random path satisfied the constraints")
    return SearchResult(best_path, best_cost, done)


def xu_evaluations(*, t0: float, k: int, factor: float, limit: float) -> int:
    """Paths drawn by Algorithm 1: K per temperature while T > limit, plus the first.

    Parameters
    ----------
    t0, k, factor, limit : float
        The schedule (``XU_SCHEDULE``).

    Returns
    -------
    int
        960,501 for the published schedule.
    """
    levels = 0
    temperature = t0
    while temperature > limit:
        levels += 1
        temperature *= factor
    return levels * k + 1


def annealing_xu(
    problem: Problem,
    *,
    rng: np.random.Generator,
    t0: float = XU_SCHEDULE["t0"],
    k: int = int(XU_SCHEDULE["k"]),
    factor: float = XU_SCHEDULE["factor"],
    limit: float = XU_SCHEDULE["limit"],
    progress: Progress | None = None,
) -> SearchResult:
    """Xu et al.'s Algorithm 1 with the acceptance test corrected; returns the best seen.

    Parameters
    ----------
    problem : Problem
        The normalized matrix, kind, extremes and pins.
    rng : numpy.random.Generator
        Draws the paths and the acceptance tests.
    t0, k, factor, limit : float
        The schedule (``XU_SCHEDULE``).
    progress : callable ``(done, total) -> None``, optional
        After each batch; may raise ``Cancelled``.

    Returns
    -------
    SearchResult
        The best path seen, its cost and the paths drawn.
    """
    total = xu_evaluations(t0=t0, k=k, factor=factor, limit=limit)
    paths, lengths = sample_paths(problem, rng, 1)
    current = float(problem.costs(paths, lengths)[0])
    best_cost, best_path = current, tuple(int(v) for v in paths[0, : lengths[0]])
    temperature, in_level, done = t0, 0, 1
    while done < total:
        count = min(BATCH, total - done)
        paths, lengths = sample_paths(problem, rng, count)
        costs = problem.costs(paths, lengths)
        draws = rng.random(count)
        for cost, draw in zip(costs.tolist(), draws.tolist(), strict=True):
            delta = cost - current
            if delta <= 0 or draw < math.exp(-delta / temperature):
                current = cost
            in_level += 1
            if in_level == k:
                in_level, temperature = 0, temperature * factor
        best_cost, best_path = _best_of_batch(paths, lengths, costs, best_cost, best_path)
        done += count
        if progress is not None:
            progress(done, total)
    return SearchResult(best_path, best_cost, done)

"""Where a motion-path search starts, and the random moves that kick it out of a local optimum.

Shared by the full-neighbourhood search (``path.local``) and the candidate-list search
(``path.sparse``).
"""

from __future__ import annotations

import numpy as np

from herdstudio.core.order.path.cost import min_length
from herdstudio.core.order.path.search import Problem


def start_path(problem: Problem) -> list[int]:
    """The shortest allowed path: the extremes, the pinned nodes in order, one more if needed.

    Parameters
    ----------
    problem : Problem
        The normalized matrix, kind, extremes and pins.

    Returns
    -------
    list of int
        A half path e1 .. e2, or a full cycle of at least 3 nodes.
    """
    e1, e2 = problem.extremes
    pinned = list(problem.pinned)
    if problem.kind == "half":
        inner = [v for v in pinned if v not in (e1, e2)]
        reverse = (e1 in pinned and pinned.index(e1) == len(pinned) - 1) or (
            e2 in pinned and pinned.index(e2) == 0
        )
        return [e1, *(inner[::-1] if reverse else inner), e2]
    cycle = pinned or [e1]
    for extreme in (e1, e2):
        if extreme not in cycle:
            cycle.append(extreme)
    if len(cycle) < 3:
        others = [v for v in range(problem.size) if v not in cycle]
        costs = [problem.cost([*cycle, v]) for v in others]
        cycle.append(others[int(np.argmin(costs))])
    return cycle


def kick(problem: Problem, path: list[int], rng: np.random.Generator, strength: int) -> list[int]:
    """``strength`` random moves (remove, insert, replace, reverse, relocate) that stay valid.

    Parameters
    ----------
    problem : Problem
        The problem the path must stay valid for.
    path : list of int
        The path to kick.
    rng : numpy.random.Generator
        Draws the moves.
    strength : int
        Random moves made (20 tries each).

    Returns
    -------
    list of int
        The kicked path.
    """
    for _ in range(strength):
        for _attempt in range(20):
            unused = np.ones(problem.size, bool)
            unused[path] = False
            candidate = random_move(problem, path, unused, rng)
            if candidate is not None and problem.allows(candidate):
                path = candidate
                break
    return path


def random_move(
    problem: Problem, path: list[int], unused: np.ndarray, rng: np.random.Generator
) -> list[int] | None:
    """A kick: one random remove, insert, replace, reverse or relocate of ``path``, or
    None where the drawn move cannot apply.

    Parameters
    ----------
    problem : Problem
        The problem (its kind and size).
    path : list of int
        The path to change.
    unused : (N,) bool ndarray
        The nodes outside the path.
    rng : numpy.random.Generator
        Draws the move.

    Returns
    -------
    list of int or None
        The changed path (not checked against the problem's constraints), or None.
    """
    length = len(path)
    lo, hi = (0, length) if problem.kind == "full" else (1, length - 1)
    move = int(rng.integers(5))
    if move in (0, 2) and (hi - lo < 1 or (move == 0 and length <= min_length(problem.kind))):
        return None
    outside = np.flatnonzero(unused) if move in (1, 2) else None
    if outside is not None and len(outside) == 0:
        return None
    if move == 0:  # remove
        i = int(rng.integers(lo, hi))
        return path[:i] + path[i + 1 :]
    if move == 1:  # insert
        at = int(rng.integers(1, length + (problem.kind == "full")))
        return path[:at] + [int(rng.choice(outside))] + path[at:]
    if move == 2:  # replace
        i = int(rng.integers(lo, hi))
        return path[:i] + [int(rng.choice(outside))] + path[i + 1 :]
    if hi - lo < 2:
        return None
    s, t = sorted(int(x) for x in rng.choice(np.arange(lo, hi), size=2, replace=False))
    if move == 3:  # reverse
        return path[:s] + path[s : t + 1][::-1] + path[t + 1 :]
    rest = path[:s] + path[s + 1 :]  # relocate
    return rest[:t] + [path[s]] + rest[t:]

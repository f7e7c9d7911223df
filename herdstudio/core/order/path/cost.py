"""The motion-path cost (report §2.2.1, Eq. 2-5), with every detail fixed.

- Distances are divided by the largest distance among the kept snapshots (the
  report's alpha is a normalization), so every step and ``Cs``, ``Cd`` lie in [0, 1].
- The steps are the distances between consecutive path nodes; a full cycle also
  counts its closing step, last -> first.
- ``Cs`` = mean of the steps; ``Cu`` = population variance of the steps;
  ``Cd`` = mean distance over all ordered pairs i != j of path nodes.
- ``C = Cs + lambda1 * Cu + lambda2 * (1 - Cd)``, lambda1 = 2.5, lambda2 = 0.5.
- A half cycle is an open path from one extremal node to the other (L >= 2 nodes); a
  full cycle is a closed path through both extremal nodes (L >= 3).

The cost depends on a path only through five sums (steps, squared steps, their count,
pairwise distances, node count), which is what makes incremental and batched
evaluation cheap (``aggregate_cost``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from herdstudio.core.project.model import LAMBDA1, LAMBDA2, CycleKind


@dataclass(frozen=True, slots=True)
class CostTerms:
    """The cost of one path and its parts (Eq. 2-5).

    Attributes
    ----------
    cost : float
        ``Cs + lambda1 * Cu + lambda2 * (1 - Cd)``.
    Cs, Cu, Cd : float
        Smoothness, unevenness and coverage.
    """

    cost: float
    Cs: float
    Cu: float
    Cd: float

    def as_dict(self) -> dict[str, float]:
        return {"Cs": self.Cs, "Cu": self.Cu, "Cd": self.Cd}


def min_length(kind: CycleKind) -> int:
    """Fewest nodes of a path of this kind: 2 for a half cycle, 3 for a full one.

    Parameters
    ----------
    kind : {"half", "full"}
        The cycle kind.

    Returns
    -------
    int
        2 or 3.
    """
    return 2 if kind == "half" else 3


def aggregate_cost(
    step_sum: np.ndarray | float,
    step_sq_sum: np.ndarray | float,
    steps: np.ndarray | float,
    pair_sum: np.ndarray | float,
    nodes: np.ndarray | float,
    *,
    lambda1: float = LAMBDA1,
    lambda2: float = LAMBDA2,
) -> np.ndarray | float:
    """Eq. 5 from the path's sums (broadcasts over arrays).

    ``pair_sum`` sums the distances of the unordered node pairs, so ``Cd`` =
    ``2 * pair_sum / (nodes * (nodes - 1))``.

    Parameters
    ----------
    step_sum, step_sq_sum : float or float ndarray
        Sum of the step lengths, and of their squares.
    steps, pair_sum, nodes : float or ndarray
        Step count, summed distance of the unordered node pairs, node count.
    lambda1, lambda2 : float
        Weights of ``Cu`` and of ``1 - Cd``.

    Returns
    -------
    float or float ndarray
        Eq. 5, broadcast over the inputs.
    """
    mean = step_sum / steps
    variance = np.maximum(step_sq_sum / steps - mean * mean, 0.0)
    distinction = 2.0 * pair_sum / (nodes * (nodes - 1))
    return mean + lambda1 * variance + lambda2 * (1.0 - distinction)


def path_steps(distances: np.ndarray, path: Sequence[int], kind: CycleKind) -> np.ndarray:
    """The step distances of a path, with the closing step last for a full cycle.

    Parameters
    ----------
    distances : (N, N) float ndarray
        The normalized matrix.
    path : sequence of int
        Node indices in playing order.
    kind : {"half", "full"}
        A full cycle also steps from the last node to the first.

    Returns
    -------
    (L - 1,) or (L,) float ndarray
        The steps in order.
    """
    nodes = np.asarray(path, dtype=np.intp)
    following = np.roll(nodes, -1) if kind == "full" else nodes[1:]
    return distances[nodes[: len(following)], following]


def path_cost(
    distances: np.ndarray,
    path: Sequence[int],
    kind: CycleKind,
    *,
    lambda1: float = LAMBDA1,
    lambda2: float = LAMBDA2,
) -> CostTerms:
    """Eq. 2-5 for one path over a normalized distance matrix (the reference version).

    Parameters
    ----------
    distances : (N, N) float ndarray
        Shape distances normalized to [0, 1].
    path : sequence of int
        Node indices in playing order.
    kind : {"half", "full"}
        A full cycle also steps from the last node back to the first.
    lambda1, lambda2 : float
        Weights of the unevenness ``Cu`` and of the coverage term ``1 - Cd`` (Eq. 5).

    Returns
    -------
    CostTerms
        ``cost`` = Cs + lambda1 * Cu + lambda2 * (1 - Cd) and its parts.
    """
    if len(path) < min_length(kind):
        raise ValueError(f"a {kind} cycle needs at least {min_length(kind)} nodes")
    nodes = np.asarray(path, dtype=np.intp)
    steps = path_steps(distances, nodes, kind)
    cs = float(steps.mean())
    cu = float(steps.var())
    count = len(nodes)
    cd = float(distances[np.ix_(nodes, nodes)].sum() / (count * (count - 1)))
    return CostTerms(cs + lambda1 * cu + lambda2 * (1.0 - cd), cs, cu, cd)


def played_cost(
    distances: np.ndarray,
    path: Sequence[int],
    kind: CycleKind,
    *,
    lambda1: float = LAMBDA1,
    lambda2: float = LAMBDA2,
) -> float:
    """Eq. 5 of the loop as played: a full cycle as is, a half cycle back and forth.

    The back-and-forth loop of a half path e1..e2 is e1..e2..e1: the same steps twice
    (so the same Cs and Cu), and every inner frame shown twice, which lowers its Cd
    (a frame and its repeat are at distance 0). ``cycle="auto"`` compares these.

    Parameters
    ----------
    distances : (N, N) float ndarray
        The normalized matrix.
    path : sequence of int
        Node indices in playing order.
    kind : {"half", "full"}
        How the path is played.
    lambda1, lambda2 : float
        Weights of ``Cu`` and of ``1 - Cd``.

    Returns
    -------
    float
        Eq. 5 of the played loop.
    """
    if kind == "full":
        return path_cost(distances, path, kind, lambda1=lambda1, lambda2=lambda2).cost
    nodes = np.asarray(path, dtype=np.intp)
    loop = np.concatenate([nodes, nodes[-2:0:-1]])
    steps = path_steps(distances, nodes, "half")
    frames = len(loop)
    cd = float(distances[np.ix_(loop, loop)].sum() / (frames * (frames - 1)))
    return float(steps.mean() + lambda1 * steps.var() + lambda2 * (1.0 - cd))


def batch_costs(
    distances: np.ndarray,
    paths: np.ndarray,
    lengths: np.ndarray,
    kind: CycleKind,
    *,
    lambda1: float = LAMBDA1,
    lambda2: float = LAMBDA2,
) -> np.ndarray:
    """Eq. 5 for many paths at once: ``paths`` (B, W) int, row b valid up to ``lengths[b]``.

    Entries past a row's length are ignored (any node index may sit there).

    Parameters
    ----------
    distances : (N, N) float ndarray
        The normalized matrix.
    paths : (B, W) int ndarray
        One path per row.
    lengths : (B,) int ndarray
        Nodes of each row that count.
    kind : {"half", "full"}
        A full cycle also steps from the last node to the first.
    lambda1, lambda2 : float
        Weights of ``Cu`` and of ``1 - Cd``.

    Returns
    -------
    (B,) float ndarray
        Eq. 5 of each path.
    """
    count, width = paths.shape
    lengths = np.asarray(lengths, dtype=np.intp)
    rows = np.arange(count)
    valid = np.arange(width)[None, :] < lengths[:, None]
    steps = distances[paths[:, :-1], paths[:, 1:]] * valid[:, 1:]
    step_sum = steps.sum(axis=1)
    step_sq_sum = (steps * steps).sum(axis=1)
    n_steps = lengths - 1
    if kind == "full":
        closing = distances[paths[rows, lengths - 1], paths[:, 0]]
        step_sum = step_sum + closing
        step_sq_sum = step_sq_sum + closing * closing
        n_steps = lengths
    members = np.zeros((count, len(distances)))
    np.put_along_axis(members, np.where(valid, paths, paths[:, :1]), 1.0, axis=1)
    pair_sum = 0.5 * np.einsum("bi,bi->b", members @ distances, members)
    return aggregate_cost(
        step_sum, step_sq_sum, n_steps, pair_sum, lengths, lambda1=lambda1, lambda2=lambda2
    )


def step_deltas(
    new: Sequence[np.ndarray], old: Sequence[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """How the sums of steps and of squared steps change when the steps ``old`` give way
    to the steps ``new`` (arrays of step lengths, added then subtracted left to right).

    Parameters
    ----------
    new, old : sequence of float ndarray
        Step lengths that come and go, all of one (broadcastable) shape.

    Returns
    -------
    (float ndarray, float ndarray)
        The change of the step sum and of the squared step sum.
    """
    ds1, ds2 = new[0], new[0] * new[0]
    for step in new[1:]:
        ds1, ds2 = ds1 + step, ds2 + step * step
    for step in old:
        ds1, ds2 = ds1 - step, ds2 - step * step
    return ds1, ds2


def swap_deltas(
    at: Callable[[np.ndarray, np.ndarray], np.ndarray],
    u: np.ndarray,
    v: np.ndarray,
    around_u: tuple[np.ndarray, np.ndarray],
    around_v: tuple[np.ndarray, np.ndarray],
) -> tuple[np.ndarray, np.ndarray]:
    """How the sums of steps and of squared steps change when nodes ``u`` and ``v`` (never
    neighbours on the path) trade places; ``around_u`` are u's (previous, next) nodes.

    Parameters
    ----------
    at : callable ``(a, b) -> d[a, b]``
        Gathers distances of node index arrays.
    u, v : int ndarray
        The nodes that trade places, one pair per element.
    around_u, around_v : (int ndarray, int ndarray)
        Each node's previous and next node on the path.

    Returns
    -------
    (float ndarray, float ndarray)
        The change of the step sum and of the squared step sum.
    """
    (ua, ub), (va, vb) = around_u, around_v
    new = [at(ua, v), at(v, ub), at(va, u), at(u, vb)]
    return step_deltas(new, [at(ua, u), at(u, ub), at(va, v), at(v, vb)])


def removal_deltas(
    d: np.ndarray, a: np.ndarray, v: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """How the sums of steps and of squared steps change when each node ``v`` is cut out
    from between its neighbours ``a`` and ``b``.

    Parameters
    ----------
    d : (N, N) float ndarray
        The normalized matrix.
    a, v, b : int ndarray
        Node indices, one removal per element.

    Returns
    -------
    (float ndarray, float ndarray)
        The change of the step sum and of the squared step sum.
    """
    return step_deltas([d[a, b]], [d[a, v], d[v, b]])

"""The motion path through the snapshot graph (report §2.2): outliers, extremes, the cycle.

``order_cycle(D)`` takes a symmetric shape-distance matrix and returns the snapshots
in playing order:

1. Excluded snapshots are dropped. A snapshot whose smallest distance to the others
   exceeds ``mu + c * sigma`` of those smallest distances (c = 2.0) is an outlier and
   left out (forced extremes and pinned snapshots never are).
2. The extremal nodes are the two kept snapshots farthest apart (or those forced).
3. Distances are divided by the largest distance among the kept snapshots and the
   path minimizing Eq. 5 (``path_cost``) is searched for, as a half cycle (an open path
   from one extreme to the other) or a full cycle (a closed path through both).
4. ``cycle="auto"`` optimizes both and compares them as they will be played
   (``path.cost.played_cost``): a full cycle loops as it is; a half cycle plays back
   and forth, e1..e2..e1, with the same steps (so the same Cs and Cu) but every inner
   frame shown twice, which lowers its Cd. The lower Eq. 5 cost of the two loops wins
   (ties: half). On a loop in shape space (a gallop, a walk: the way back differs from
   the way out) the closed path earns its closing step by showing frames the open one
   cannot reach without a jump or a zigzag; on a segment (a wing beat, whose down-swing
   mirrors its up-swing) the open path already shows every state and its back-and-forth
   loop has short, even steps, while a closed path must jump back or zigzag.

The returned order is canonical: a half cycle runs from extremes[0] to extremes[1]
(forced extremes in the order given, else the one first in input order first); a full
cycle starts at its node first in input order (or the forced first extreme) and runs
toward that node's lower-numbered neighbour. With two or more pinned snapshots, the
order reads the pinned ones forward (a full cycle then starts at pinned[0]).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, fields

import numpy as np

from herdstudio.core.errors import OrderingError
from herdstudio.core.order.path import sparse as path_sparse
from herdstudio.core.order.path.cost import LAMBDA1, LAMBDA2, path_cost, played_cost
from herdstudio.core.order.path.local import iterated_local_search
from herdstudio.core.order.path.nodes import check_distances, find_extremes, find_outliers
from herdstudio.core.order.path.sampling import (
    XU_SCHEDULE,
    annealing_xu,
    random_search,
    xu_evaluations,
)
from herdstudio.core.order.path.search import (
    EXHAUSTIVE_LIMIT,
    Problem,
    SearchResult,
    count_paths,
    exhaustive,
)
from herdstudio.core.progress import span
from herdstudio.core.project.model import Cycle, CycleKind, Progress, RngLike, as_rng

CYCLES = ("auto", "half", "full")
METHODS = ("default", "random", "annealing-xu", "exhaustive", "local")
"""``default`` = exhaustive where there are at most EXHAUSTIVE_LIMIT paths, else ``local``.

``local`` is the full-neighbourhood search (``path.local``) up to
``path.sparse.FULL_LIMIT`` kept snapshots and the candidate-list search
(``path.sparse``) above, which keeps big flocks fast and small."""


@dataclass(frozen=True, slots=True)
class OrderResult:
    """A motion cycle as indices into the input matrix.

    It holds the fields it shares with ``Cycle``, which ``as_cycle`` names by id.

    Attributes
    ----------
    order : tuple of int
        Row indices in playing order.
    kind : {"full", "half"}
    cost : float
        Eq. 5.
    terms : dict of str to float
        ``Cs``, ``Cu``, ``Cd``.
    outliers : tuple of int
    extremes : (int, int)
        The two extremal nodes.
    method : str
        The search that found it.
    evaluations : int
        Paths costed.
    alternatives : dict of str to float
        The best cost found for each kind tried (both for ``cycle="auto"``).
    loop_costs : dict of str to float
        The cost of each as played (``path.cost.played_cost``).
    """

    order: tuple[int, ...]
    kind: CycleKind
    cost: float
    terms: dict[str, float]
    outliers: tuple[int, ...]
    extremes: tuple[int, int]
    method: str
    evaluations: int
    alternatives: dict[str, float] = field(default_factory=dict)
    loop_costs: dict[str, float] = field(default_factory=dict)

    def as_cycle(
        self, view: str, ids: Sequence[str], inputs: str, *, outliers: Sequence[str] = ()
    ) -> Cycle:
        """The project's ``Cycle`` of this result: each index field named by ``ids``.

        Parameters
        ----------
        view : str
            The view the cycle orders.
        ids : sequence of str
            The snapshot id of each row of the matrix that was ordered.
        inputs : str
            The cycle's fingerprint (``ordering.cycle_inputs``).
        outliers : sequence of str
            Snapshots left out before the search, listed first among the outliers.

        Returns
        -------
        Cycle
            Built from the fields ``Cycle`` declares: its ``"ids"`` fields from indices.
        """
        values: dict = {"view": view, "inputs": inputs}
        for f in fields(Cycle):
            if f.name not in values:
                value = getattr(self, f.name)
                ids_field = f.metadata.get("saved") == "ids"
                values[f.name] = tuple(ids[i] for i in value) if ids_field else value
        values["outliers"] = (*outliers, *values["outliers"])
        return Cycle(**{**values, "terms": dict(self.terms)})


def order_cycle(
    distances: np.ndarray,
    *,
    cycle: str = "auto",
    method: str = "default",
    lambda1: float = LAMBDA1,
    lambda2: float = LAMBDA2,
    c: float = 2.0,
    rng: RngLike = None,
    extremes: tuple[int, int] | None = None,
    pinned: Sequence[int] = (),
    excluded: Sequence[int] = (),
    budget: int | None = None,
    progress: Progress | None = None,
) -> OrderResult:
    """Order the snapshots of a distance matrix into a motion cycle (see module docstring).

    ``budget`` is the number of random paths for ``"random"`` (default: as many as
    ``"annealing-xu"`` draws, 960,501) or the number of kicks for ``"local"``.
    Raises ``OrderingError`` for a bad matrix, too few snapshots, all snapshots
    identical, or constraints that cannot be met.

    Parameters
    ----------
    distances : (N, N) float ndarray
        Symmetric, non-negative shape distances (``shape_context.distance_matrix``).
    cycle : {"auto", "half", "full"}
        A half cycle plays back and forth, a full one loops; ``"auto"`` tries both.
    method : str
        The search (``METHODS``): ``"default"``, ``"local"``, ``"annealing-xu"``,
        ``"random"`` or ``"exhaustive"``.
    lambda1, lambda2 : float
        Weights of unevenness and coverage in the cost (report Eq. 5).
    c : float
        Outlier threshold mu + c * sigma on the nearest-neighbour distances.
    rng : numpy.random.Generator, int or None
        Randomness of the search.
    extremes : (int, int), optional
        Force the two extremal nodes (row indices).
    pinned : sequence of int
        Nodes that must be on the path, in this relative order.
    excluded : sequence of int
        Nodes to leave out.
    budget : int, optional
        Paths for ``"random"``, kicks for ``"local"``.
    progress : callable ``(done, total) -> None``, optional
        May raise ``Cancelled``.

    Returns
    -------
    OrderResult
        ``order`` as row indices of ``distances`` in playing order, with its kind, cost
        and terms.

    Raises
    ------
    OrderingError
        A bad matrix, too few snapshots, all snapshots identical, or constraints that
        cannot be met.

    Examples
    --------
    >>> x = np.array([0.0, 1, 2, 3, 4, 5])  # six poses along one stroke
    >>> result = order_cycle(np.abs(x[:, None] - x[None]), cycle="half", rng=0)
    >>> result.order, result.kind, result.extremes
    ((0, 1, 2, 3, 4, 5), 'half', (0, 5))
    """
    if cycle not in CYCLES:
        raise OrderingError(f"unknown cycle {cycle!r}; use one of {', '.join(CYCLES)}")
    if method not in METHODS:
        raise OrderingError(f"unknown optimizer {method!r}; use one of {', '.join(METHODS)}")
    d = check_distances(distances)
    kept, outliers, ends, pins = _select(
        d, c=c, extremes=extremes, pinned=pinned, excluded=excluded
    )
    scale = float(d[np.ix_(kept, kept)].max())
    if scale <= 0:
        raise OrderingError(
            "all snapshots are identical (every distance is 0): there is no motion to order"
        )
    local = {v: i for i, v in enumerate(kept)}
    normalized = d[np.ix_(kept, kept)] / scale
    problems = [
        Problem(
            normalized,
            kind,
            (local[ends[0]], local[ends[1]]),
            tuple(local[v] for v in pins),
            lambda1,
            lambda2,
        )
        for kind in _kinds(cycle, len(kept), len(outliers))
    ]
    results = _optimize(problems, method, as_rng(rng), budget, progress)
    loops = {
        k: played_cost(normalized, r.path, k, lambda1=lambda1, lambda2=lambda2)  # type: ignore[arg-type]
        for k, r in results.items()
    }
    kind = min(results, key=lambda k: (loops[k], k != "half"))
    best = results[kind]
    order = _canonical([kept[v] for v in best.path], kind, ends, pins, forced=extremes is not None)
    terms = path_cost(normalized, [local[v] for v in order], kind, lambda1=lambda1, lambda2=lambda2)
    return OrderResult(
        order=tuple(order),
        kind=kind,  # type: ignore[arg-type]
        cost=terms.cost,
        terms=terms.as_dict(),
        outliers=tuple(outliers),
        extremes=ends,
        method=method,
        evaluations=sum(r.evaluations for r in results.values()),
        alternatives={k: r.cost for k, r in results.items()},
        loop_costs=loops,
    )


def _kinds(cycle: str, kept: int, outliers: int) -> list[CycleKind]:
    """The cycle kinds to optimize: both for ``auto`` (a full cycle needs 3 snapshots)."""
    kinds: list[CycleKind] = ["half", "full"] if cycle == "auto" else [cycle]  # type: ignore[list-item]
    if kept >= 3:
        return kinds
    if "half" not in kinds:
        raise OrderingError(
            f"a full cycle needs 3 snapshots, only {kept} are left after {outliers} "
            "outlier(s) and the exclusions"
        )
    return ["half"]


def _optimize(
    problems: list[Problem],
    method: str,
    rng: np.random.Generator,
    budget: int | None,
    progress: Progress | None,
) -> dict[str, SearchResult]:
    """Run the optimizer on each problem, each with its own seed drawn from ``rng``.

    Under ``cycle="auto"`` a kind the constraints rule out (a half cycle whose pinned
    order puts an extreme in the middle) is skipped, so the other kind is chosen.
    """
    seeds = rng.integers(2**63, size=len(problems))
    errors = [_feasible_error(p) for p in problems]
    if all(errors):
        raise OrderingError(str(errors[0]))
    results: dict[str, SearchResult] = {}
    for index, problem in enumerate(problems):
        if errors[index]:
            continue
        part = span(progress, 1000 * index, 1000 * (index + 1), 1000 * len(problems))
        generator = np.random.default_rng(seeds[index])
        results[problem.kind] = _search(problem, method, generator, budget, part)
    return results


def _select(
    d: np.ndarray,
    *,
    c: float,
    extremes: tuple[int, int] | None,
    pinned: Sequence[int],
    excluded: Sequence[int],
) -> tuple[list[int], list[int], tuple[int, int], tuple[int, ...]]:
    """Kept nodes, outliers, extremes and pins after checking the user's constraints."""
    count = len(d)
    named = {"excluded": excluded, "pinned": pinned, "extremes": extremes or ()}
    for what, values in named.items():
        for v in values:
            if not 0 <= int(v) < count:
                raise OrderingError(f"{what}: snapshot {v} does not exist (0..{count - 1})")
    out = {int(v) for v in excluded}
    pins = tuple(int(v) for v in pinned)
    if len(set(pins)) != len(pins):
        raise OrderingError("pinned: a snapshot is pinned twice")
    protected = set(pins) | {int(v) for v in extremes or ()}
    if protected & out:
        v = min(protected & out)
        raise OrderingError(f"snapshot {v} is excluded but also pinned or forced as an extreme")
    if extremes is not None and int(extremes[0]) == int(extremes[1]):
        raise OrderingError("the two forced extremes must be different snapshots")
    usable = [v for v in range(count) if v not in out]
    if len(usable) < 3:
        raise OrderingError(
            f"at least 3 usable snapshots are needed to order a motion, got {len(usable)}"
        )
    outliers = [v for v in find_outliers(d, usable, c=c) if v not in protected]
    kept = [v for v in usable if v not in outliers]
    forced = extremes is not None
    ends = (int(extremes[0]), int(extremes[1])) if forced else find_extremes(d, kept)
    return kept, outliers, ends, pins


def _feasible_error(problem: Problem) -> str | None:
    """Why the constraints rule this problem out: a half path keeps its extremes at the ends."""
    if problem.kind != "half":
        return None
    where = [i for i, v in enumerate(problem.pinned) if v in problem.extremes]
    if any(0 < i < len(problem.pinned) - 1 for i in where):
        return (
            "a half cycle starts and ends at its extremes, but the pinned order puts an "
            "extreme between other pinned snapshots"
        )
    if len(where) == 2 and problem.pinned[0] == problem.pinned[-1]:
        return "the pinned order cannot hold both extremes at one end"
    return None


def _search(
    problem: Problem,
    method: str,
    rng: np.random.Generator,
    budget: int | None,
    progress: Progress | None,
) -> SearchResult:
    """Run one optimizer on one problem."""
    if method == "default":
        small = count_paths(problem.size, problem.kind) <= EXHAUSTIVE_LIMIT
        method = "exhaustive" if small else "local"
    if method == "exhaustive":
        if count_paths(problem.size, problem.kind) > 50 * EXHAUSTIVE_LIMIT:
            raise OrderingError(
                f"exhaustive search over {problem.size} snapshots would take too long; "
                "use the default optimizer"
            )
        return exhaustive(problem, progress=progress)
    if method == "local":
        if problem.size > path_sparse.FULL_LIMIT:
            return path_sparse.sparse_local_search(
                problem, rng=rng, kicks=budget, progress=progress
            )
        return iterated_local_search(problem, rng=rng, kicks=budget, progress=progress)
    if method == "random":
        evaluations = budget or xu_evaluations(**XU_SCHEDULE)  # type: ignore[arg-type]
        return random_search(problem, rng=rng, evaluations=evaluations, progress=progress)
    return annealing_xu(problem, rng=rng, progress=progress)


def _canonical(
    order: list[int],
    kind: str,
    ends: tuple[int, int],
    pins: Sequence[int],
    *,
    forced: bool,
) -> list[int]:
    """Rotate/reflect a cycle into the documented reading order."""
    if kind == "half":
        if order[0] != ends[0]:
            order = order[::-1]
        if len(pins) >= 2 and order.index(pins[0]) > order.index(pins[1]):
            order = order[::-1]
        return order
    if len(pins) >= 2:
        start = pins[0]
    elif forced:
        start = ends[0]
    else:
        start = min(order)
    i = order.index(start)
    order = order[i:] + order[:i]
    if len(pins) >= 3:
        if order.index(pins[1]) > order.index(pins[2]):
            order = [order[0]] + order[1:][::-1]
        return order
    if order[-1] < order[1]:
        order = [order[0]] + order[1:][::-1]
    return order

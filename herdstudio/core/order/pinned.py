"""A hand-made cycle order, scored exactly and at once: Eq. 2-5 of that order, no search.

When the user reorders the cycle strip, leaves a frame out or brings one back, the new
order *is* the cycle: the GUI pins it (``pinned_constraints``) and scores it here with
``path_cost`` over the stored distance matrix, normalized exactly as ``order_cycle``
normalizes it (by the largest distance among the kept snapshots: not excluded, and not
an outlier unless the order holds it), so the cost matches what the optimizer would
report for the same path. Which stored distances are still usable is the pipeline's
question (``pipeline.usable_distances``): the caller passes them in. The result's
``inputs`` is the project's ``cycle_inputs``, so the hand-made cycle is fresh and saved
as such.

Moving an extreme never fails: a half cycle's extremes are the ends of its order (the
snapshot the user moved to an end becomes the new extreme); a full cycle has no ends,
its extremes are the two snapshots of the order farthest apart (or the forced pair).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from herdstudio.core.errors import OrderingError
from herdstudio.core.order.ordering import cycle_inputs
from herdstudio.core.order.path.cost import min_length, path_cost
from herdstudio.core.order.path.nodes import check_distances, find_extremes, find_outliers
from herdstudio.core.project.model import (
    Cycle,
    CycleKind,
    Distances,
    OrderingConstraints,
    Project,
)


def pinned_constraints(
    old: OrderingConstraints | None, order: Sequence[str], kind: CycleKind
) -> OrderingConstraints:
    """The constraints that pin ``order``: a half cycle's ends become its forced extremes.

    A full cycle keeps forced extremes that are still in the order and drops the others.

    Parameters
    ----------
    old : OrderingConstraints or None
        The view's constraints before the edit.
    order : sequence of str
        The snapshot ids in their new playing order.
    kind : {"half", "full"}
        The cycle's kind.

    Returns
    -------
    OrderingConstraints
    """
    order = tuple(order)
    old = old or OrderingConstraints()
    if kind == "half":
        extremes: tuple[str, str] | None = (order[0], order[-1])
    else:
        extremes = old.extremes
        if extremes is not None and not set(extremes) <= set(order):
            extremes = None
    return dataclasses.replace(old, pinned=order, extremes=extremes)


def score_order(
    project: Project,
    view_id: str,
    order: Sequence[str],
    kind: CycleKind,
    *,
    distances: Distances | None,
) -> Cycle:
    """The view's cycle played in exactly ``order``: its Eq. 2-5 cost, terms and extremes.

    Parameters
    ----------
    project : Project
        Read only; it already holds the edit (constraints, excluded flags).
    view_id : str
        The view whose cycle is scored.
    order : sequence of str
        Snapshot ids in playing order.
    kind : {"half", "full"}
        The cycle's kind.
    distances : Distances or None
        The view's stored distances when they still hold every usable snapshot
        (``pipeline.usable_distances``); None when they are missing or out of date.

    Returns
    -------
    Cycle
        The order with its cost, terms, outliers and extremes; its ``inputs`` are the
        project's ``cycle_inputs``, so it is fresh.

    Raises
    ------
    OrderingError
        The order is too short, repeats or names a snapshot that is excluded or not in
        the view, or ``distances`` is None (compute them first).
    """
    order = tuple(order)
    if len(order) < min_length(kind):
        raise OrderingError(f"a {kind} cycle needs at least {min_length(kind)} snapshots")
    if len(set(order)) != len(order):
        raise OrderingError("a snapshot appears twice in the order")
    for sid in order:
        snapshot = project.snapshots.get(sid)
        if snapshot is None or snapshot.view != view_id or snapshot.excluded:
            why = "is excluded from" if snapshot is not None and snapshot.excluded else "is not in"
            raise OrderingError(f"snapshot {sid!r} {why} view {view_id!r}")
    if distances is None:
        raise OrderingError(f"the shape distances of view {view_id!r} are missing or out of date")
    ids = list(distances.snapshot_ids)
    index = {sid: i for i, sid in enumerate(ids)}
    matrix = check_distances(distances.matrix)
    path = [index[sid] for sid in order]
    usable = [index[s.id] for s in project.snapshots_of(view_id, include_excluded=False)]
    constraints = project.constraints.get(view_id) or OrderingConstraints()
    protected = set(path) | {index[s] for s in constraints.extremes or () if s in index}
    c = project.parameters.outlier_c
    outliers = [v for v in find_outliers(matrix, usable, c=c) if v not in protected]
    kept = [v for v in usable if v not in outliers]
    scale = float(matrix[np.ix_(kept, kept)].max())
    if scale <= 0:
        raise OrderingError("all snapshots are identical (every distance is 0): nothing to order")
    params = project.parameters
    terms = path_cost(matrix / scale, path, kind, lambda1=params.lambda1, lambda2=params.lambda2)
    return Cycle(
        view=view_id,
        order=order,
        kind=kind,
        cost=terms.cost,
        terms=terms.as_dict(),
        outliers=tuple(ids[v] for v in outliers),
        extremes=_extremes(matrix, order, path, kind, constraints),
        inputs=cycle_inputs(project, view_id),
    )


def _extremes(
    matrix: np.ndarray,
    order: tuple[str, ...],
    path: list[int],
    kind: CycleKind,
    constraints: OrderingConstraints,
) -> tuple[str, str]:
    """A half cycle's ends; a full cycle's forced pair, else its two farthest snapshots."""
    if kind == "half":
        return order[0], order[-1]
    if constraints.extremes is not None and set(constraints.extremes) <= set(order):
        return constraints.extremes
    first, second = find_extremes(matrix, path)
    return order[path.index(first)], order[path.index(second)]

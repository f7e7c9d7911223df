"""The ordering steps of a project: a view's shape distances, then its motion cycle.

Each step has an ``*_inputs`` fingerprint of everything its result depends on, so the
pipeline and the GUI can tell a fresh result from a stale one:

- distances: the ids of the view's snapshots that are not excluded, the digest of
  each oriented (flipped) mask, the flipped flags, and the shape parameters
  (points, shape method, shape cost, rotation invariance);
- cycle: the distances' fingerprint, the cost and search parameters (lambda1,
  lambda2, outlier c, cycle kind, optimizer, seed) and the view's constraints
  (forced extremes, pinned order).

Excluded snapshots are left out of the distance matrix altogether, and so are partial
cut-outs (``left_out``: an animal hidden behind another, a fragment) unless
``Parameters.leave_out_partial`` is off, and those seen from the front or behind, lying
down or only a piece (``view_pose``) unless ``Parameters.leave_out_view_pose`` is off,
except where the user pinned them or forced them as an extreme; the cycle is searched
over the matrix's snapshots (outliers are found among them), less the snapshots flagged
as a calf that would break it (``view_pose.breaking_calves``, counted as outliers).
``left_out_reasons`` says why each snapshot not in the cycle is not.
"""

from __future__ import annotations

import numpy as np

from herdstudio.core.errors import OrderingError
from herdstudio.core.order.left_out import not_in_cycle_reasons, view_partials
from herdstudio.core.order.path.motion import order_cycle
from herdstudio.core.order.shape_context import distance_matrix
from herdstudio.core.order.view_pose import (
    breaking_calves,
    reason_rank,
    view_calves,
    view_reasons,
)
from herdstudio.core.project.model import (
    Cycle,
    Distances,
    OrderingConstraints,
    Progress,
    Project,
    Snapshot,
    fingerprint,
    mask_digest,
)


def _ordered_snapshots(project: Project, view_id: str) -> list[Snapshot]:
    if view_id not in project.views:
        raise OrderingError(f"there is no view {view_id!r} in the project")
    left_out = ordered_left_out(project, view_id)
    return [
        s for s in project.snapshots_of(view_id, include_excluded=False) if s.id not in left_out
    ]


def left_out_reasons(project: Project, view_id: str) -> dict[str, str]:
    """Why each snapshot of the view is not in its cycle, by id (``left_out``).

    Parameters
    ----------
    project : Project
        Read only.
    view_id : str
        The view.

    Returns
    -------
    dict of str to str
        Excluded by hand, partial, its view or pose, a calf, outlier, or not chosen by the
        optimizer.
    """
    return left_out_and_flagged(project, view_id)[0]


def left_out_and_flagged(project: Project, view_id: str) -> tuple[dict[str, str], dict[str, str]]:
    """``left_out_reasons`` and ``flagged_reasons`` of one view, each rule run once.

    The graph panel and ``info`` show both; asked apart, the view/pose and calf rules
    would run twice over every snapshot.

    Parameters
    ----------
    project : Project
        Read only.
    view_id : str
        The view.

    Returns
    -------
    left_out, flagged : dict of str to str
        The reasons by snapshot id.
    """
    left, kept = _left_out_and_kept(project, view_id)
    calves = flagged_calves(project, view_id)
    reasons = not_in_cycle_reasons(project, view_id, partials=left, calves=calves)
    cycle = project.cycles.get(view_id)
    if cycle is not None:
        calves = {k: v for k, v in calves.items() if k in cycle.order}
    return reasons, {**kept, **calves}


def ordered_left_out(project: Project, view_id: str) -> dict[str, str]:
    """The snapshots the ordering leaves out before it starts, and why.

    Partial ones, then those whose view or pose does not belong (each rule unless its
    option is off; pieces first, then lying, then front or rear views), except those the
    user pinned or forced as an extreme, while at least 3 snapshots are left (partial
    ones: all or none).

    Parameters
    ----------
    project : Project
        Read only.
    view_id : str
        The view.

    Returns
    -------
    dict of str to str
        The reason by snapshot id.
    """
    return _left_out_and_kept(project, view_id)[0]


def flagged_reasons(project: Project, view_id: str) -> dict[str, str]:
    """Snapshots the ordering keeps although a rule flags them, and why.

    A calf whose shape fits the cycle, a view or pose kept by a pin or because fewer than
    3 would be left.

    Parameters
    ----------
    project : Project
        Read only.
    view_id : str
        The view.

    Returns
    -------
    dict of str to str
        The reason by snapshot id.
    """
    return left_out_and_flagged(project, view_id)[1]


def _left_out_and_kept(project: Project, view_id: str) -> tuple[dict[str, str], dict[str, str]]:
    """(left out before ordering, flagged by the view/pose rule but kept), with reasons."""
    params = project.parameters
    constraints = _constraints(project, view_id)
    chosen = set(constraints.pinned) | set(constraints.extremes or ())
    total = len(project.snapshots_of(view_id, include_excluded=False))
    partials = view_partials(project, view_id) if params.leave_out_partial else {}
    left = {k: v for k, v in partials.items() if k not in chosen}
    if total - len(left) < 3:
        left = {}
    views = view_reasons(project, view_id) if params.leave_out_view_pose else {}
    kept = {}
    for sid, why in sorted(views.items(), key=lambda item: reason_rank(item[1])):
        if sid in left:
            continue
        if sid in chosen:
            kept[sid] = f"{why} (kept: pinned)"
        elif total - len(left) <= 3:
            kept[sid] = f"{why} (kept: fewer than 3 snapshots would be left)"
        else:
            left[sid] = why
    return left, kept


def flagged_calves(project: Project, view_id: str) -> dict[str, str]:
    """The ordered snapshots of the view flagged as a calf (proportions unlike the herd's).

    Parameters
    ----------
    project : Project
        Read only.
    view_id : str
        The view.

    Returns
    -------
    dict of str to str
        Why, by snapshot id; empty when ``Parameters.leave_out_view_pose`` is off.
    """
    if not project.parameters.leave_out_view_pose or view_id not in project.views:
        return {}
    ids = [s.id for s in _ordered_snapshots(project, view_id)]
    return view_calves(project, view_id, ids)


def distances_inputs(project: Project, view_id: str) -> str:
    """Fingerprint of what the view's distance matrix is computed from.

    Parameters
    ----------
    project : Project
        Read only.
    view_id : str
        The view.

    Returns
    -------
    str
        The ``inputs`` a current ``Distances`` of the view carries.
    """
    params = project.parameters
    snapshots = [
        [s.id, mask_digest(s.oriented_mask()), s.flipped]
        for s in _ordered_snapshots(project, view_id)
    ]
    shape = [params.points, params.shape_method, params.shape_cost, params.rotation_invariant]
    return fingerprint("distances", snapshots, shape)


def compute_distances(
    project: Project, view_id: str, *, progress: Progress | None = None
) -> Distances:
    """The shape-distance matrix of the view's snapshots that are not excluded.

    Parameters
    ----------
    project : Project
        Read only; its ``parameters`` choose the shape method.
    view_id : str
        The view whose snapshots are compared.
    progress : callable ``(done, total) -> None``, optional
        May raise ``Cancelled``.

    Returns
    -------
    Distances
        ``matrix`` (N, N) float64 with rows in ``snapshot_ids`` order, and the ``inputs``
        fingerprint ``pipeline.status`` compares.

    Raises
    ------
    OrderingError
        Fewer than 3 snapshots to compare.
    MaskError
        An empty or too small mask, naming the snapshot.
    """
    snapshots = _ordered_snapshots(project, view_id)
    if len(snapshots) < 3:
        raise OrderingError(
            f"view {view_id!r} has {len(snapshots)} snapshot(s) to order; cut out at least 3"
        )
    params = project.parameters
    matrix = distance_matrix(
        [s.oriented_mask() for s in snapshots],
        n_points=params.points,
        method=params.shape_method,
        cost=params.shape_cost,
        rotation_invariant=params.rotation_invariant,
        names=[f"snapshot {s.id!r}" for s in snapshots],
        progress=progress,
    )
    return Distances(
        snapshot_ids=tuple(s.id for s in snapshots),
        matrix=matrix,
        inputs=distances_inputs(project, view_id),
    )


def _constraints(project: Project, view_id: str) -> OrderingConstraints:
    return project.constraints.get(view_id) or OrderingConstraints()


def cycle_inputs(project: Project, view_id: str) -> str:
    """Fingerprint of what the view's motion cycle is computed from.

    Parameters
    ----------
    project : Project
        Read only.
    view_id : str
        The view.

    Returns
    -------
    str
        The ``inputs`` a current ``Cycle`` of the view carries (it includes the
        distances' fingerprint).
    """
    params = project.parameters
    constraints = _constraints(project, view_id)
    search = [
        params.lambda1,
        params.lambda2,
        params.outlier_c,
        params.cycle,
        params.optimizer,
        params.seed,
    ]
    extremes = list(constraints.extremes) if constraints.extremes else None
    chosen = [extremes, list(constraints.pinned)]
    calves = sorted(flagged_calves(project, view_id))
    if calves:  # only then: cycles saved before the calf rule stay fresh
        chosen.append(calves)
    return fingerprint("cycle", distances_inputs(project, view_id), search, chosen)


def compute_cycle(
    project: Project,
    view_id: str,
    *,
    distances: Distances | None = None,
    progress: Progress | None = None,
) -> Cycle:
    """The view's motion cycle, from ``distances`` when given (else computed now).

    Whether stored distances are current is the pipeline's question
    (``pipeline.is_fresh``): its cycle step passes them in when they are.

    Parameters
    ----------
    project : Project
        Read only; its ``parameters`` and the view's ``constraints`` steer the search.
    view_id : str
        The view to order.
    distances : Distances, optional
        The view's current distances (``compute_distances`` of this project); computed
        now when not given.
    progress : callable ``(done, total) -> None``, optional
        May raise ``Cancelled``.

    Returns
    -------
    Cycle
        Snapshot ids in playing order, with kind, cost, terms, outliers and extremes.

    Raises
    ------
    OrderingError
        Constraints naming snapshots not in the view (or excluded), and what
        ``path.motion.order_cycle`` refuses.
    """
    if distances is None:
        distances = compute_distances(project, view_id, progress=progress)
    ids = list(distances.snapshot_ids)
    index = {sid: i for i, sid in enumerate(ids)}
    constraints = _constraints(project, view_id)

    def position(sid: str, what: str) -> int:
        if sid not in index:
            known = project.snapshots.get(sid)
            why = "is excluded" if known is not None and known.view == view_id else "is not in"
            raise OrderingError(f"{what} snapshot {sid!r} {why} view {view_id!r}")
        return index[sid]

    extremes = None
    if constraints.extremes is not None:
        first, second = constraints.extremes
        extremes = (position(first, "extreme"), position(second, "extreme"))
    pinned = [position(sid, "pinned") for sid in constraints.pinned]
    calves = _breaking_calves(project, view_id, distances, extremes, pinned)
    keep = [i for i, sid in enumerate(ids) if sid not in calves]
    renumber = {old: new for new, old in enumerate(keep)}
    extremes = None if extremes is None else (renumber[extremes[0]], renumber[extremes[1]])
    pinned = [renumber[i] for i in pinned]
    ids = [ids[i] for i in keep]
    params = project.parameters
    result = order_cycle(
        distances.matrix[np.ix_(keep, keep)],
        cycle=params.cycle,
        method=params.optimizer,
        lambda1=params.lambda1,
        lambda2=params.lambda2,
        c=params.outlier_c,
        rng=params.seed,
        extremes=extremes,
        pinned=pinned,
        progress=progress,
    )
    return result.as_cycle(view_id, ids, cycle_inputs(project, view_id), outliers=calves)


def _breaking_calves(
    project: Project,
    view_id: str,
    distances: Distances,
    extremes: tuple[int, int] | None,
    pinned: list[int],
) -> list[str]:
    """The flagged calves (not pinned, not a forced extreme) that would break the cycle,
    unless leaving them out would leave fewer than 3 snapshots."""
    ids = list(distances.snapshot_ids)
    chosen = {ids[i] for i in (*pinned, *(extremes or ()))}
    flagged = [s for s in flagged_calves(project, view_id) if s in ids and s not in chosen]
    if not flagged:
        return []
    breaking = breaking_calves(distances.matrix, ids, flagged)
    return list(breaking) if len(ids) - len(breaking) >= 3 else []

"""The project's link step: link the motion cycles of its two views through their fits.

``compute_link`` gathers each view's fitted cycle (poses, silhouettes and placements on
the oriented masks) and hands the pair to ``linking.link_views``; ``link_inputs`` is the
fingerprint that tells when a stored link is stale. Apart from ``posing`` because it
reads two whole views rather than fitting one snapshot.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from herdstudio.core.errors import LinkError
from herdstudio.core.pose.kinematics import Placement
from herdstudio.core.pose.linking import ViewCycle, link_views
from herdstudio.core.pose.posing import mask_placement, view_template
from herdstudio.core.project.model import Link, Project, fingerprint, mask_digest

LINK_VERSION = "link-2"
"""Bumped when the linking method changes, so links made by an older method are stale."""


def link_inputs(project: Project) -> str:
    """Fingerprint of what the link reads: both cycles, their fits' poses and placements,
    the silhouettes (the shared link measures them) and the views' axes.

    Parameters
    ----------
    project : Project
        The first two views with a cycle are read; fewer is not an error.

    Returns
    -------
    str
    """
    views = _linked_views(project, strict=False)
    parts = []
    for view_id in views:
        cycle = project.cycles[view_id]
        fits = {}
        for sid in cycle.order:
            fit = project.fits.get(sid)
            snapshot = project.snapshots.get(sid)
            fits[sid] = (
                None
                if fit is None or snapshot is None
                else [_rounded_pose(fit.pose), fit.placement, mask_digest(snapshot.mask)]
            )
        axis = project.views[view_id].axis
        parts.append([view_id, str(axis), cycle.kind, list(cycle.order), fits])
    return fingerprint(LINK_VERSION, parts)


def compute_link(project: Project, *, method: str = "auto") -> Link:
    """Link the cycles of the project's two views through their fits (``linking.link_views``).

    Parameters
    ----------
    project : Project
        Read only: exactly two views with a cycle, every snapshot of both cycles fitted.
    method : {"auto", "shared", "report"}
        ``"auto"``: the joint positions both views see (Eq. 8 when the axes are nearly
        parallel); ``"shared"``; or ``"report"`` (Eq. 7-8 on the quaternions).

    Returns
    -------
    Link
        The shift and direction that best align the two cycles, the cost of every shift in
        both directions, the confidence and the frame pairs.

    Raises
    ------
    LinkError
        Not exactly two views with a cycle, unfitted snapshots, or templates with no
        joint in common; the message says which.
    """
    first, second = _linked_views(project, strict=True)
    joints = _shared_joints(project, first, second)
    cycles = [_view_cycle(project, view_id) for view_id in (first, second)]
    result = link_views(cycles[0], cycles[1], method=method, joints=joints)
    return Link(
        views=(first, second),
        shift=result.shift,
        reversed=result.reversed,
        costs=tuple(float(c) for c in result.costs),
        pairs=result.pairs,
        inputs=link_inputs(project),
        method=result.method,
        costs_forward=tuple(float(c) for c in result.costs_forward),
        costs_reversed=tuple(float(c) for c in result.costs_reversed),
        confidence=result.confidence,
        ambiguous=result.ambiguous,
    )


def _linked_views(project: Project, *, strict: bool) -> list[str]:
    with_cycles = [v for v in project.views if v in project.cycles]
    if len(with_cycles) == 2 or not strict:
        return with_cycles[:2]
    if len(project.views) < 2:
        raise LinkError(
            f"linking needs two views (say side and top); this project has {len(project.views)}"
        )
    if len(with_cycles) < 2:
        missing = [v for v in project.views if v not in project.cycles]
        raise LinkError(
            f"view(s) {', '.join(missing)} have no motion cycle yet: order their snapshots first"
        )
    raise LinkError(
        f"linking needs exactly two views with a cycle; this project has {len(with_cycles)} "
        f"({', '.join(with_cycles)})"
    )


def _shared_joints(project: Project, first: str, second: str) -> list[str]:
    names_a = view_template(project, first).names
    names_b = set(view_template(project, second).names)
    shared = [n for n in names_a if n in names_b]
    if not shared:
        raise LinkError(f"views {first!r} and {second!r} use templates with no joint in common")
    return shared


def _view_cycle(project: Project, view_id: str) -> ViewCycle:
    """A view's cycle for linking: fitted poses, silhouettes and placements on them."""
    order = _fitted_order(project, view_id)
    snapshots = [project.snapshots[sid] for sid in order]
    return ViewCycle(
        view_template(project, view_id),
        project.views[view_id].axis,
        [project.fits[sid].pose for sid in order],
        project.cycles[view_id].kind,
        masks=[snapshot.oriented_mask() for snapshot in snapshots],
        placements=[
            mask_placement(snapshot, Placement.from_dict(project.fits[snapshot.id].placement))
            for snapshot in snapshots
        ],
    )


def _fitted_order(project: Project, view_id: str) -> tuple[str, ...]:
    order = project.cycles[view_id].order
    missing = [sid for sid in order if sid not in project.fits]
    if missing:
        raise LinkError(
            f"view {view_id!r}: snapshot(s) {', '.join(missing)} have no fitted skeleton; "
            "fit them first"
        )
    return tuple(order)


def _rounded_pose(pose: Mapping[str, Sequence[float]]) -> dict[str, list[float]]:
    return {name: [round(float(c), 6) for c in q] for name, q in sorted(pose.items())}

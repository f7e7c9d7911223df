"""Project-level pose steps: fit a snapshot, correct a fit by hand, link two views.

Fits store their placement in *photo* pixels (the snapshot's bbox offset and its
``flipped`` mirroring are folded in), so a fit can be drawn straight over the photo;
the fitter itself works on the snapshot's oriented mask. A hand edit keeps the fit's
``inputs`` (it is a correction of the current mask, not stale) and sets ``manual``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from herdstudio.core.errors import FitError, LinkError, TemplateError
from herdstudio.core.pose import fitting
from herdstudio.core.pose.kinematics import (
    Placement,
    global_rotations,
    quat_about,
    quat_multiply,
    quat_normalize,
    skeleton_2d,
    view_basis,
)
from herdstudio.core.pose.linking import ViewCycle, link_views
from herdstudio.core.pose.render import skeleton_polygons
from herdstudio.core.pose.skeleton import (
    Template,
    builtin_templates,
    load_template,
    template_to_json,
)
from herdstudio.core.project.model import (
    Fit,
    Link,
    Progress,
    Project,
    Snapshot,
    fingerprint,
    mask_digest,
)

Quaternion = tuple[float, float, float, float]


# --- templates and placements -----------------------------------------------------------------


def view_template(project: Project, view_id: str) -> Template:
    """The template of a view: a built-in name, or a JSON path relative to the project.

    Parameters
    ----------
    project : Project
    view_id : str

    Returns
    -------
    Template

    Raises
    ------
    FitError
        For an unknown view.
    TemplateError
        For a name that is neither built in nor a ``.json`` file, or a bad file.
    """
    view = _view(project, view_id)
    name = view.template
    if name in builtin_templates():
        return load_template(name)
    path = Path(name)
    if not path.is_absolute() and project.folder is not None:
        path = project.folder / path
    if path.suffix != ".json":
        raise TemplateError(
            f"view {view_id!r}: template {name!r} is neither a built-in template "
            f"({', '.join(builtin_templates())}) nor a .json file"
        )
    return load_template(path)


def photo_placement(snapshot: Snapshot, placement: Placement) -> Placement:
    """A placement on the snapshot's oriented mask expressed in photo pixels.

    Parameters
    ----------
    snapshot : Snapshot
    placement : Placement
        In the pixels of ``snapshot.oriented_mask()``.

    Returns
    -------
    Placement
        The inverse of ``mask_placement``.
    """
    x, y, w, _ = snapshot.bbox
    if snapshot.flipped:
        return Placement(
            x + w - 1 - placement.tx, y + placement.ty, placement.scale, not placement.flip
        )
    return Placement(x + placement.tx, y + placement.ty, placement.scale, placement.flip)


def mask_placement(snapshot: Snapshot, placement: Placement) -> Placement:
    """A placement in photo pixels expressed on the snapshot's oriented mask.

    Parameters
    ----------
    snapshot : Snapshot
    placement : Placement
        In photo pixels.

    Returns
    -------
    Placement
        The inverse of ``photo_placement``.
    """
    x, y, w, _ = snapshot.bbox
    if snapshot.flipped:
        return Placement(
            x + w - 1 - placement.tx, placement.ty - y, placement.scale, not placement.flip
        )
    return Placement(placement.tx - x, placement.ty - y, placement.scale, placement.flip)


# --- fitting ----------------------------------------------------------------------------------


def fit_inputs(project: Project, snapshot_id: str) -> str:
    """Fingerprint of what a snapshot's fit depends on: mask, bbox, view, template, method.

    Also the seed, the fit budget and, once the view has a heading, its facing.

    Parameters
    ----------
    project : Project
    snapshot_id : str

    Returns
    -------
    str

    Raises
    ------
    FitError
        An unknown snapshot or view.
    TemplateError
        As for ``view_template``.
    """
    snapshot = _snapshot(project, snapshot_id)
    view = _view(project, snapshot.view)
    axis = view.axis if isinstance(view.axis, str) else [float(c) for c in view.axis]
    flip = view_flip(project, snapshot.view)
    facing = () if flip is None else (flip,)  # fits made before headings stay fresh
    return fingerprint(
        "fit",
        mask_digest(snapshot.oriented_mask()),
        list(snapshot.bbox),
        snapshot.flipped,
        axis,
        template_to_json(view_template(project, snapshot.view)),
        project.parameters.fit_method,
        project.parameters.seed,
        fitting.DEFAULT_BUDGET,
        *facing,
    )


def view_flip(project: Project, view_id: str) -> bool | None:
    """The one skeleton facing of a view's fits, None when unknown.

    From the view's heading (``heading.compute_heading``): every oriented mask of the view
    faces the herd, so every fit faces it too, never backwards.

    Parameters
    ----------
    project : Project
    view_id : str

    Returns
    -------
    bool or None
        True for facing left; None without a heading or with ``auto_heading`` off (the
        project and the view's id are all it reads).
    """
    heading = project.headings.get(view_id)
    if heading is None or not project.parameters.auto_heading:
        return None
    return heading.facing == "left"


def compute_fit(
    project: Project,
    snapshot_id: str,
    *,
    init: Fit | Mapping[str, Quaternion] | None = None,
    locked: Sequence[str] = (),
    progress: Progress | None = None,
) -> Fit:
    """Fit the view's template to a snapshot (the project's fit method and seed).

    ``init`` (a Fit, or a pose) starts from that pose and stays local; a Fit's placement
    is reused too. ``locked`` joints keep the ``init`` rotation.

    Parameters
    ----------
    project : Project
        Read only: the snapshot's mask and view, the view's template, the fit method and
        seed.
    snapshot_id : str
        The snapshot to fit.
    init : Fit or dict of str to (w, x, y, z), optional
        Where to start.
    locked : sequence of str
        Joints that keep the ``init`` rotation.
    progress : callable ``(done, total) -> None``, optional
        May raise ``Cancelled``.

    Returns
    -------
    Fit
        Its ``placement`` in photo pixels (x right, y down; the snapshot's bbox offset and
        ``flipped`` mirroring folded in), so it draws straight over the photo.

    Raises
    ------
    FitError
        An unknown snapshot or view.
    TemplateError
        A template that cannot be loaded, or a locked joint it does not have.
    MaskError
        The snapshot's mask is empty.
    """
    snapshot = _snapshot(project, snapshot_id)
    view = _view(project, snapshot.view)
    template = view_template(project, snapshot.view)
    pose, placement = None, None
    if isinstance(init, Fit):
        pose = init.pose
        placement = mask_placement(snapshot, Placement.from_dict(init.placement))
    elif init is not None:
        pose = init
    result = fitting.fit_pose(
        template,
        snapshot.oriented_mask(),
        axis=view.axis,
        method=project.parameters.fit_method,
        init=pose,
        init_placement=placement,
        locked=locked,
        rng=project.parameters.seed,
        progress=progress,
        flip=view_flip(project, snapshot.view),
    )
    return Fit(
        snapshot_id=snapshot_id,
        template=view.template,
        pose=result.pose,
        placement=photo_placement(snapshot, result.placement).as_dict(),
        iou=result.iou,
        inputs=fit_inputs(project, snapshot_id),
        locked=tuple(locked),
    )


def refit(project: Project, fit: Fit, *, progress: Progress | None = None) -> Fit:
    """Refit the unlocked joints of a fit from its current pose (its locked joints kept).

    Parameters
    ----------
    project : Project
        Read only.
    fit : Fit
        The fit to refine; its ``manual`` flag is kept.
    progress : callable ``(done, total) -> None``, optional
        May raise ``Cancelled``.

    Returns
    -------
    Fit
    """
    new = compute_fit(project, fit.snapshot_id, init=fit, locked=fit.locked, progress=progress)
    return replace(new, manual=fit.manual)


# --- manual override --------------------------------------------------------------------------


def set_joint_rotation(
    project: Project, fit: Fit, joint: str, rotation: Sequence[float], *, lock: bool = True
) -> Fit:
    """A copy of ``fit`` with one joint's local rotation replaced (a hand edit).

    The IoU is recomputed and the fit is marked ``manual``.

    Parameters
    ----------
    project : Project
        Read only.
    fit : Fit
    joint : str
        The joint's name.
    rotation : sequence of 4 floats
        A quaternion (w, x, y, z); normalised here.
    lock : bool
        Add the joint to ``locked`` so a refit keeps it.

    Returns
    -------
    Fit

    Raises
    ------
    FitError
        For a zero or non-finite quaternion, or an unknown snapshot.
    TemplateError
        For an unknown joint.
    """
    snapshot = _snapshot(project, fit.snapshot_id)
    template = view_template(project, snapshot.view)
    template.index(joint)
    try:
        q = quat_normalize(np.asarray(rotation, float).reshape(4))
    except ValueError as error:
        raise FitError(f"joint {joint!r}: {error}") from None
    pose = dict(fit.pose)
    pose[joint] = tuple(float(c) for c in (q if q[0] >= 0 else -q))
    locked = tuple(fit.locked) + ((joint,) if lock and joint not in fit.locked else ())
    return replace(
        fit,
        pose=pose,
        iou=_fit_iou(project, snapshot, template, pose, fit.placement),
        inputs=fit_inputs(project, fit.snapshot_id),
        locked=locked,
        manual=True,
    )


def drag_joint(project: Project, fit: Fit, joint: str, xy: Sequence[float]) -> Fit:
    """Turn the parent of ``joint`` in the picture plane so that ``joint`` points at ``xy``.

    The parent's rotation is the one edited (and locked), as when dragging a bone's tip.

    Parameters
    ----------
    project : Project
        Read only.
    fit : Fit
    joint : str
        The joint whose handle was dropped.
    xy : sequence of 2 floats
        Where it was dropped, photo pixels.

    Returns
    -------
    Fit
        ``fit`` itself when the drop leaves the bone's direction undefined.

    Raises
    ------
    FitError
        For the root (move the placement instead).
    TemplateError
        For an unknown joint.
    """
    snapshot = _snapshot(project, fit.snapshot_id)
    view = _view(project, snapshot.view)
    template = view_template(project, snapshot.view)
    j = template.index(joint)
    parent = int(template.parents[j])
    if parent < 0:
        raise FitError(f"{joint!r} is the root: move the whole skeleton with the placement")
    placement = Placement.from_dict(fit.placement)
    points = placement.apply(skeleton_2d(template, fit.pose, view.axis))
    now = points[j] - points[parent]
    wanted = np.asarray(xy, float) - points[parent]
    if np.linalg.norm(now) < 1e-9 or np.linalg.norm(wanted) < 1e-9:
        return fit
    image_delta = math.atan2(wanted[1], wanted[0]) - math.atan2(now[1], now[0])
    delta = image_delta if placement.flip else -image_delta  # image y points down
    grand = int(template.parents[parent])
    frame = np.eye(3) if grand < 0 else global_rotations(template, fit.pose)[grand]
    axis = frame.T @ view_basis(view.axis).axis
    q = quat_multiply(quat_about(axis, delta), np.asarray(fit.pose[template.names[parent]]))
    return set_joint_rotation(project, fit, template.names[parent], q)


def skeleton_xy(project: Project, fit: Fit) -> np.ndarray:
    """Photo-pixel positions of a fit's joints, in template order (for overlays).

    Parameters
    ----------
    project : Project
    fit : Fit

    Returns
    -------
    (J, 2) float ndarray
    """
    snapshot = _snapshot(project, fit.snapshot_id)
    template = view_template(project, snapshot.view)
    uv = skeleton_2d(template, fit.pose, _view(project, snapshot.view).axis)
    return Placement.from_dict(fit.placement).apply(uv)


def bone_outlines(project: Project, fit: Fit) -> dict[str, np.ndarray]:
    """Photo-pixel outline of every drawn bone ellipse, keyed by its joint.

    Parameters
    ----------
    project : Project
    fit : Fit

    Returns
    -------
    dict of str to (16, 2) float ndarray
    """
    snapshot = _snapshot(project, fit.snapshot_id)
    template = view_template(project, snapshot.view)
    uv = skeleton_2d(template, fit.pose, _view(project, snapshot.view).axis)
    polygons, drawn = skeleton_polygons(template, uv)
    placed = Placement.from_dict(fit.placement).apply(polygons)
    return {template.names[j]: poly for j, poly in zip(drawn, placed, strict=True)}


def _fit_iou(project, snapshot, template, pose, placement) -> float:
    local = mask_placement(snapshot, Placement.from_dict(placement))
    axis = _view(project, snapshot.view).axis
    return fitting.measure_iou(template, pose, axis, local, snapshot.oriented_mask())


# --- linking ----------------------------------------------------------------------------------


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


def _snapshot(project: Project, snapshot_id: str) -> Snapshot:
    try:
        return project.snapshots[snapshot_id]
    except KeyError:
        raise FitError(f"no snapshot {snapshot_id!r} in the project") from None


def _view(project: Project, view_id: str):
    try:
        return project.views[view_id]
    except KeyError:
        raise FitError(f"no view {view_id!r} in the project") from None

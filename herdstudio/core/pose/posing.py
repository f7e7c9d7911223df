"""Project-level fitting: a view's template, photo and mask placements, fitting a snapshot.

Fits store their placement in *photo* pixels (the snapshot's bbox offset and its
``flipped`` mirroring are folded in), so a fit can be drawn straight over the photo
(``skeleton_xy``, ``bone_outlines``); the fitter itself works on the snapshot's oriented
mask. The corrections of a fit by hand (``hand_edits``) and the link of two views
(``link_step``) build on these steps in modules of their own.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from herdstudio.core.errors import FitError, TemplateError
from herdstudio.core.pose import fitting
from herdstudio.core.pose.kinematics import Placement, skeleton_2d
from herdstudio.core.pose.render import skeleton_polygons
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.pose.template_json import builtin_templates, load_template, template_to_json
from herdstudio.core.project.model import Fit, Progress, Project, Snapshot, fingerprint, mask_digest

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


# --- a fit in photo pixels -------------------------------------------------------------------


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

"""Hand edits of a fit: set one joint's rotation, or drag a joint in the picture plane.

A hand edit keeps the fit's ``inputs`` (it is a correction of the current mask, not
stale), recomputes the IoU on the snapshot's oriented mask, sets ``manual`` and locks the
edited joint so that a refit keeps it. Apart from ``posing`` because these are the fit
page's corrections of a fit, not the fit step itself.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from herdstudio.core.errors import FitError
from herdstudio.core.pose import fitting
from herdstudio.core.pose.kinematics import Placement, global_rotations, skeleton_2d
from herdstudio.core.pose.posing import _snapshot, _view, fit_inputs, mask_placement, view_template
from herdstudio.core.pose.quaternions import quat_about, quat_multiply, quat_normalize
from herdstudio.core.pose.view_axes import view_basis
from herdstudio.core.project.model import Fit, Project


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


def _fit_iou(project, snapshot, template, pose, placement) -> float:
    local = mask_placement(snapshot, Placement.from_dict(placement))
    axis = _view(project, snapshot.view).axis
    return fitting.measure_iou(template, pose, axis, local, snapshot.oriented_mask())

"""Fitting a template skeleton to a silhouette: in-plane joint angles and a 2-D placement.

The fit maximises IoU (Eq. 6) between the silhouette and the skeleton drawn as bone
ellipses, over one in-plane angle per joint (report §3.2.1: rotations stay in the
projection plane; bones leaning out of it may also tilt, see below) and the placement
(translation, scale, horizontal flip). It runs on a
working canvas (the silhouette's box, longer side ``side`` pixels) with anti-aliased
drawing against the mask's pixel coverage, so the score changes smoothly with sub-pixel
moves; the reported ``iou`` is then measured on the mask itself.

What keeps the pose plausible (the report's Fig. 9: limbs folded onto each other or
into the body to game the IoU must not win):

1. joint limits (per view, from the template) are hard bounds on every angle;
2. a pull towards the rest pose, ``rest_weight * sum(share_j * angle_j**2)`` (radians),
   where ``share_j`` is the part of the drawing joint j moves: an angle leaves rest only
   for a real gain, and joints the silhouette cannot see stay at rest;
3. a fold penalty, ``overlap_weight * max(0, O - O_rest - 3% |S|) / |S|``, with O the
   area where limbs (mirror-paired bones and what hangs from them) overlap the trunk:
   a leg tucked into the belly costs what it hides. Limbs overlapping each other (legs
   crossing in a side view) are free, and area drawn off the canvas counts as false
   positives, so a limb cannot be hidden off-picture either;
4. a local search: it grows the pose from the root and then refines it in small steps,
   it does not hunt for a global optimum far from rest.

``method="default"`` (``fit.search.search_default``): start hypotheses (both flips, the
two best whole-body tilts of each) are placed (pattern search from bbox and moments) and
grown from the root (each joint scanned with the bones below it hidden); the two best
are refined (coarse scans of joint pairs, sweeps of picture-plane and local steps from
the root to the leaves, inverse kinematics aiming limbs at uncovered blobs, placement
moves that keep the feet planted) and the better one is swept twice more, polished by
a (1+1) evolution strategy over all parameters, and the leftover budget goes to
restarts of joint pairs. With ``foreshorten`` (the default), bones that lean out of the
picture plane in the template (a goose's wings seen from the side or above, not a
horse's legs seen from the side) may also tilt out of it, shorter or longer in the
picture, within the limits of the view that looks along the tilt axis (``fit.tilt``):
a quarter of the budget is kept for it, used after the polish (mirror pairs tilt
together, each tilt tried with the bones below straightened), and the tilt is pulled
towards rest like the angles. Templates and views with no such bone fit as before.
``method="random"``: the report's search, random angles within
the limits for all joints at once, the best IoU kept. Both count every IoU evaluation
against ``budget``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from herdstudio.core.errors import FitError, MaskError
from herdstudio.core.pose.fit.objective import BudgetExhausted, Objective
from herdstudio.core.pose.fit.search import search_default, search_random, settle_limbs
from herdstudio.core.pose.kinematics import Placement, Pose, ViewAxis
from herdstudio.core.pose.outline import initial_placement
from herdstudio.core.pose.planar import PlanarChain
from herdstudio.core.pose.render import FIT_SIDE, WorkingCanvas, iou, render_skeleton
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.project.model import Progress, RngLike, as_rng

METHODS = ("default", "random")
DEFAULT_BUDGET = 5000
REPORT_SIDE = 1024  # the final IoU is measured with the mask scaled to at most this side


@dataclass(frozen=True, eq=False)
class FitResult:
    """A fitted pose: ``placement`` is in the mask's pixels; ``iou`` measured there.

    ``angles`` are the in-plane angles in degrees relative to the rest pose (the fit's
    parameters); ``working_iou`` is the IoU on the working canvas the search ran on;
    ``tilts`` how far each joint turned out of the picture plane (degrees, ``fit.tilt``).

    Attributes
    ----------
    pose : dict of str to (w, x, y, z)
        Unit quaternion per joint, every joint of the template.
    placement : Placement
    iou : float
        In [0, 1].
    evaluations : int
        IoU evaluations the search spent.
    angles : dict of str to float
    working_iou : float
    tilts : dict of str to float
    """

    pose: dict[str, tuple[float, float, float, float]]
    placement: Placement
    iou: float
    evaluations: int
    angles: dict[str, float]
    working_iou: float
    tilts: dict[str, float] = field(default_factory=dict)


def fit_pose(
    template: Template,
    mask: np.ndarray,
    *,
    axis: ViewAxis = "side",
    method: str = "default",
    init: Pose | None = None,
    init_placement: Placement | None = None,
    locked: Sequence[str] = (),
    budget: int = DEFAULT_BUDGET,
    rng: RngLike = None,
    progress: Progress | None = None,
    side: int = FIT_SIDE,
    rest_weight: float = 0.03,
    overlap_weight: float = 0.5,
    flip: bool | None = None,
    foreshorten: bool = True,
) -> FitResult:
    """Fit ``template`` to the bool silhouette ``mask`` seen along ``axis``.

    ``init`` starts from a pose (joint -> quaternion) instead of the rest pose and
    ``init_placement`` (mask pixels) from a placement instead of bbox/moments; with
    ``init`` the search stays local (refinement, no coarse scans). ``locked`` joints
    keep their ``init`` rotation. ``budget`` caps the number of IoU evaluations.
    ``flip`` fixes the skeleton's facing (True: facing left), as decided once for a
    whole view; None tries both (a lone silhouette).

    Parameters
    ----------
    template : Template
        The skeleton to fit.
    mask : (H, W) bool ndarray
        The silhouette, True = the animal.
    axis : str or (x, y, z)
        The direction from the animal to the camera (``view_axes`` conventions).
    method : {"default", "random"}
        The search; ``"random"`` is the report's.
    init : dict of str to (w, x, y, z), optional
        A start pose (unit quaternions per joint); the search then stays local.
    init_placement : Placement, optional
        A start placement in mask pixels.
    locked : sequence of str
        Joints that keep their ``init`` rotation.
    budget : int
        IoU evaluations, at least 10.
    rng : numpy.random.Generator, int or None
        Randomness of the search.
    progress : callable ``(done, total) -> None``, optional
        Counts evaluations; may raise ``Cancelled``.
    side : int
        The working canvas's longer side in pixels.
    rest_weight, overlap_weight : float
        Penalties on leaving the rest pose and on limbs overlapping.
    flip : bool or None
        The skeleton's facing (True: facing left), decided once per view; None tries both.
    foreshorten : bool
        Let bones that lean out of the picture plane tilt out of it (shorter or longer in
        the picture, ``fit.tilt``) as well as turn in it; the default method only.

    Returns
    -------
    FitResult
        ``pose`` (unit quaternions w, x, y, z per joint), ``placement`` mapping the
        skeleton onto mask pixels (x right, y down), and its IoU.

    Raises
    ------
    FitError
        An unknown method or too small a budget.
    TemplateError
        A locked joint the template does not have.
    MaskError
        An empty mask.
    """
    if method not in METHODS:
        raise FitError(f"unknown fit method {method!r}: use one of {', '.join(METHODS)}")
    if budget < 10:
        raise FitError(f"the fit budget must be at least 10 IoU evaluations, not {budget}")
    for name in locked:
        template.index(name)
    mask = np.asarray(mask, bool)
    canvas = WorkingCanvas.from_mask(mask, side=side)
    chain = PlanarChain(template, axis, init)
    objective = Objective(
        chain,
        canvas,
        budget=budget,
        progress=progress,
        rest_weight=rest_weight,
        overlap_weight=overlap_weight,
    )
    active = _active_joints(chain, locked)
    starts = _start_placements(mask, template, axis, init, init_placement, canvas, flip)
    try:
        if method == "random":
            search_random(objective, starts, active, as_rng(rng))
        else:
            search_default(
                objective,
                starts,
                active,
                as_rng(rng),
                local=init is not None,
                foreshorten=foreshorten,
            )
    except BudgetExhausted:
        pass
    theta, placement_canvas = objective.best_theta, objective.best_placement
    objective.use_chain(objective.best_chain, theta)
    chain = objective.chain
    if method == "default":
        theta = settle_limbs(objective, theta, placement_canvas)
    pose = chain.pose(theta)
    placement = canvas.to_mask(placement_canvas)
    return FitResult(
        pose=pose,
        placement=placement,
        iou=measure_iou(template, pose, axis, placement, mask),
        evaluations=objective.evaluations,
        angles={
            n: math.degrees(a)
            for n, a in zip(template.names, chain.total_angles(theta), strict=True)
        },
        working_iou=objective.best_iou,
        tilts={n: math.degrees(t) for n, t in zip(template.names, chain.tilts, strict=True)},
    )


def measure_iou(
    template: Template, pose: Pose, axis: ViewAxis, placement: Placement, mask: np.ndarray
) -> float:
    """IoU of the drawn skeleton with ``mask``, at most ``REPORT_SIDE`` pixels a side.

    Parameters
    ----------
    template, pose, axis
        As for ``kinematics.skeleton_2d``.
    placement : Placement
        In ``mask`` pixels.
    mask : (H, W) bool array_like

    Returns
    -------
    float
        In [0, 1]; for a mask larger than ``REPORT_SIDE`` both are scaled down first.

    Raises
    ------
    MaskError
        An empty mask.
    """
    mask = np.asarray(mask, bool)
    if not mask.any():
        raise MaskError("the mask is empty: it has no foreground pixel")
    factor = min(1.0, REPORT_SIDE / max(mask.shape))
    if factor < 1.0:
        canvas = WorkingCanvas.from_mask(mask, side=REPORT_SIDE, margin=0.15)
        drawn = render_skeleton(
            template, pose, axis, canvas.to_canvas(placement), canvas.target.shape
        )
        # pixels drawn outside the crop count against the fit, as at full size
        return float(iou(canvas.target > 0, drawn))
    return float(iou(mask, render_skeleton(template, pose, axis, placement, mask.shape)))


def _active_joints(chain: PlanarChain, locked: Sequence[str]) -> list[int]:
    """Joints the search may turn: not locked, not rigid, with bones below them."""
    names = chain.template.names
    locked_set = set(locked)
    return [
        j
        for j in range(len(names))
        if chain.has_children[j] and names[j] not in locked_set and chain.hi[j] > chain.lo[j]
    ]


def _start_placements(
    mask: np.ndarray,
    template: Template,
    axis: ViewAxis,
    init: Pose | None,
    init_placement: Placement | None,
    canvas: WorkingCanvas,
    flip: bool | None,
) -> list[Placement]:
    """Canvas placements to start from: the given one, or bbox/moments for each flip
    allowed (both when ``flip`` is None)."""
    if init_placement is not None:
        start = init_placement
        if flip is not None and start.flip != flip:
            start = Placement(start.tx, start.ty, start.scale, flip)
        return [canvas.to_canvas(start)]
    flips = (False, True) if flip is None else (bool(flip),)
    return [
        canvas.to_canvas(initial_placement(mask, template, axis, flip=f, pose=init)) for f in flips
    ]


def pose_angles(template: Template, pose: Pose, axis: ViewAxis) -> dict[str, float]:
    """In-plane angles (degrees, relative to rest) of an in-plane ``pose`` for ``axis``.

    Parameters
    ----------
    template, pose, axis
        As for ``kinematics.skeleton_2d``.

    Returns
    -------
    dict of str to float
        Every joint, in [-180, 180]: each joint's twist about the view axis in its
        parent's frame (what turns out of the plane is ignored).
    """
    chain = PlanarChain(template, axis, pose)
    return {n: math.degrees(a) for n, a in zip(template.names, chain.base_angles, strict=True)}


def angles_pose(template: Template, angles: Mapping[str, float], axis: ViewAxis) -> Pose:
    """The pose of in-plane angles (degrees, relative to rest; missing joints at rest).

    The inverse of ``pose_angles`` for in-plane poses.

    Parameters
    ----------
    template : Template
    angles : dict of str to float
        Degrees per joint.
    axis : {"side", "top", "front"} or (x, y, z)

    Returns
    -------
    dict of str to (w, x, y, z)
        Every joint, unit quaternions with w >= 0.

    Raises
    ------
    TemplateError
        A joint the template does not have.
    """
    chain = PlanarChain(template, axis)
    theta = np.zeros(len(template.names))
    for name, degrees in angles.items():
        theta[template.index(name)] = math.radians(degrees)
    return chain.pose(theta)

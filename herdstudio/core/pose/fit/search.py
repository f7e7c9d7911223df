"""The search strategies of ``fitting``: the default local search and the report's random one.

Both drive an ``Objective`` (which counts every IoU evaluation and raises
``BudgetExhausted`` when the budget is spent; the caller keeps the best state seen).
See ``fitting`` for the order of the default search's phases and why it stays near rest.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from herdstudio.core.pose.fit.objective import BudgetExhausted, Objective
from herdstudio.core.pose.fit.placement import (
    Tree,
    angle_grid,
    placement_search,
    scan_root,
    tip,
    two_link_ik,
)
from herdstudio.core.pose.fit.tilt import (
    same_side,
    tilt_groups,
    tilt_joints,
    tilt_range,
    tilted_chain,
)
from herdstudio.core.pose.kinematics import Placement

_KERNEL = np.ones((3, 3), np.uint8)
# degrees, and whether to straighten the bones below: a coarse pass, then a fine one
TILT_STEPS = (((15.0, 30.0, 45.0), True), ((5.0, 10.0), False))
TILT_SHARE = 0.25  # of the budget, kept for the tilts when some bone may tilt


def search_random(
    objective: Objective, starts: list[Placement], active: list[int], rng: np.random.Generator
) -> None:
    """The report's search: random angles for all joints at once; the best IoU is kept.

    Runs until the budget is spent; the objective's best state is the result.

    Parameters
    ----------
    objective : Objective
    starts : list of Placement
        On the working canvas; the one with the best rest-pose IoU is kept throughout.
    active : list of int
        Joints drawn at random, uniformly within their limits (+-pi where unlimited);
        the others stay at 0.
    rng : numpy.random.Generator

    Raises
    ------
    BudgetExhausted
        Always, when the budget is spent.
    """
    chain = objective.chain
    theta0 = np.zeros(len(chain.lo))
    best = max(starts, key=lambda p: objective.evaluate(theta0, p, by="iou"))
    lo = np.where(np.isfinite(chain.lo), chain.lo, -math.pi)[active]
    hi = np.where(np.isfinite(chain.hi), chain.hi, math.pi)[active]
    while True:
        theta = theta0.copy()
        theta[active] = rng.uniform(lo, hi)
        objective.evaluate(theta, best, by="iou")


def search_default(
    objective: Objective,
    starts: list[Placement],
    active: list[int],
    rng: np.random.Generator,
    *,
    local: bool,
    foreshorten: bool = True,
) -> None:
    """Grown start hypotheses, the two best refined, sweeps, a joint polish, tilts out
    of the picture plane (``foreshorten``, bones leaning out of it only), restarts.

    ``local`` (a refit from a given pose) skips the hypotheses, the growing, the coarse
    scans and the tilts: only shrinking steps around the given pose.

    Parameters
    ----------
    objective, starts, active, rng
        As for ``search_random``; ``starts`` are scored with the full objective.
    local : bool
    foreshorten : bool
        Keep ``TILT_SHARE`` of the budget for tilting the joints of ``fit.tilt``.

    Raises
    ------
    BudgetExhausted
        When the budget is spent: always, but for a ``local`` search that ends first.
    """
    tree = Tree.of(objective.chain, active, objective.bone_parents)
    if local:
        theta0 = np.zeros(len(objective.chain.lo))
        objective.set_state(theta0, max(starts, key=lambda p: objective.evaluate(theta0, p)))
        placement_search(objective, tree, coarse=False)
        for step in (4.0, 2.0, 1.0):
            _sweep(objective, tree, step, reach=False)
        _polish(objective, tree, rng, evaluations=objective.budget)
        return
    tilting = tilt_joints(objective.chain, active) if foreshorten else []
    full = objective.budget
    if tilting:  # the tilts get a share of the budget of their own
        objective.budget = full - int(TILT_SHARE * full)
    try:
        _in_plane(objective, starts, tree, rng, polish=full // 8)
    except BudgetExhausted:
        if not tilting:
            raise
    objective.budget = full
    if tilting:
        objective.use_chain(objective.best_chain, objective.best_theta)
        objective.set_state(objective.best_theta, objective.best_placement)
        for steps, unturn in TILT_STEPS:
            for group in tilt_groups(objective.chain, tilting, objective.theta):
                _tilt_search(objective, tree, group, steps, unturn=unturn)
            _sweep(objective, tree, 3.0, reach=False)
    while True:
        _restart_pair(objective, tree, rng)


def _in_plane(objective: Objective, starts, tree: Tree, rng, *, polish: int) -> None:
    """The in-plane search from the start hypotheses to the polish (see ``fitting``)."""
    finalists = []
    for score, theta, placement in _start_candidates(objective, starts, tree)[:2]:
        objective.set_state(theta, placement, score)
        for j in tree.active:
            _coarse_scan(objective, tree, j)
        placement_search(objective, tree, coarse=False)
        _sweep(objective, tree, 6.0, reach=True)
        finalists.append((objective.score, objective.theta.copy(), objective.placement))
    objective.set_state(*max(finalists, key=lambda c: c[0])[1:])
    for step in (3.0, 1.5):
        _sweep(objective, tree, step, reach=True)
    _polish(objective, tree, rng, evaluations=polish)


def _tilt_search(
    objective: Objective, tree: Tree, group: dict[int, float], steps, *, unturn: bool
) -> None:
    """Tilt a joint (or a mirror pair, as mirror images) out of the picture plane by
    +-``steps`` degrees, the in-plane angles of it and its children refined after each;
    the best is kept if it beats the current pose. With ``unturn`` each tilt is tried
    a second time with the bones below the group straightened (back to the base pose):
    the in-plane fit may have folded them to stand in for the shortening."""
    chain, theta, placement = objective.chain, objective.theta.copy(), objective.placement
    ranges = {j: tilt_range(chain, j) for j in group}
    refine = [k for k in tree.active if k in group or chain.parents[k] in group]
    below = np.zeros(len(theta), bool)
    for j in group:
        below |= (chain.ancestors[:, j] > 0) & (np.arange(len(theta)) != j)
    straight = np.where(below, 0.0, theta)
    starts = [theta, straight] if unturn and np.any(straight != theta) else [theta]
    best = (objective.score, chain, theta)
    for step in (math.radians(s) * sign for s in steps for sign in (1.0, -1.0)):
        deltas = {j: step * sign for j, sign in group.items()}
        if any(not ranges[j][0] <= d <= ranges[j][1] for j, d in deltas.items()):
            continue
        for start in starts:
            tilted = tilted_chain(chain, start, deltas)
            if not same_side(chain, tilted, group):
                break
            objective.use_chain(tilted)
            objective.set_state(objective.theta, placement)
            for k in refine:
                _line_search(objective, k, first_step=4.0)
            if objective.score > best[0]:
                best = (objective.score, objective.chain, objective.theta.copy())
    objective.use_chain(best[1], best[2])
    objective.set_state(best[2], placement, best[0])


def settle_limbs(objective: Objective, theta: np.ndarray, placement: Placement) -> np.ndarray:
    """Put back at rest every limb whose fitted pose the silhouette does not support.

    A limb (a mirror-paired joint under the unpaired trunk, with everything below it) is
    unsupported when less than 40% of its pixels outside the trunk lie on the silhouette,
    or when it is tucked into the trunk (under 30% outside) though at rest it hangs out:
    its bending then only hid false positives (folded against or into the body, the
    report's Fig. 9), and the plausible answer is the rest pose, not a folded one.

    Parameters
    ----------
    objective : Objective
    theta : (J,) float ndarray
        In-plane angles (radians) of the fit.
    placement : Placement
        On the working canvas.

    Returns
    -------
    (J,) float ndarray
        A copy of ``theta`` with the unsupported limbs at 0.
    """
    chain = objective.chain
    joints = chain.template.joints
    theta = theta.copy()
    for j, joint in enumerate(joints):
        parent = chain.parents[j]
        if joint.mirror is None or (parent >= 0 and joints[parent].mirror is not None):
            continue
        below = chain.ancestors[:, j] > 0
        if not np.any(theta[below] != 0):
            continue
        rest = theta.copy()
        rest[below] = 0.0
        drawn, outside, on = objective.limb_support(theta, placement, j)
        rest_drawn, rest_outside, _ = objective.limb_support(rest, placement, j)
        tucked = outside < 0.3 * drawn and rest_outside >= 0.3 * rest_drawn
        if on < 0.4 * outside or tucked:
            theta = rest
    return theta


def _sweep(objective: Objective, tree: Tree, step: float, *, reach: bool) -> None:
    """One pass root to leaves (picture-plane then local steps), limb reaching, placement."""
    for j in tree.active:
        _global_search(objective, tree, j, first_step=step)
        _line_search(objective, j, first_step=step)
    if reach:
        for j, c in tree.pairs:
            _reach_uncovered(objective, tree, j, c)
    placement_search(objective, tree, coarse=False)


def _polish(objective: Objective, tree: Tree, rng: np.random.Generator, *, evaluations: int):
    """A (1+1) evolution strategy over all angles and the placement together.

    Random joint moves of every parameter at once find the small coupled corrections
    (body a pixel lower, every leg a degree straighter) that one-at-a-time steps miss.
    The step size follows the 1/5 success rule.
    """
    active = np.array(tree.active)
    if active.size == 0:
        return
    scale = np.concatenate([np.full(active.size, math.radians(2.0)), [0.5, 0.5, 0.005]])
    sigma = 1.0
    for _ in range(evaluations):
        step = rng.normal(size=scale.size) * scale * sigma
        theta = objective.theta.copy()
        theta[active] = np.clip(
            theta[active] + step[: active.size],
            objective.chain.lo[active],
            objective.chain.hi[active],
        )
        p = objective.placement
        placement = Placement(
            p.tx + step[-3], p.ty + step[-2], p.scale * math.exp(step[-1]), p.flip
        )
        if objective.try_state(theta, placement):
            sigma = min(sigma * 1.5, 4.0)
        else:
            sigma = max(sigma * 0.9, 0.05)


# --- the start: placement, body tilt, growing ------------------------------------------------


def _start_candidates(
    objective: Objective, starts: list[Placement], tree: Tree
) -> list[tuple[float, np.ndarray, Placement]]:
    """Start hypotheses (both flips, each with its two best body tilts), each placed and
    grown from the root on a 20-degree grid; best first."""
    root_free = 0 in tree.active
    hypotheses = []
    for start in starts:
        if root_free:
            hypotheses += scan_root(objective, start, keep=2)
        else:
            hypotheses.append((np.zeros(len(objective.chain.lo)), start))
    candidates = []
    for theta, placement in hypotheses:
        objective.set_state(theta, placement)
        placement_search(objective, tree, coarse=True, planted=False)
        _grow(objective, tree.active, step=20.0)
        placement_search(objective, tree, coarse=False)
        candidates.append((objective.score, objective.theta.copy(), objective.placement))
    return sorted(candidates, key=lambda c: -c[0])


def _grow(objective: Objective, active: list[int], *, step: float) -> None:
    """Grow the skeleton from the root, shallowest joints first.

    Each joint is scanned over its range with only the bones above it and its own drawn,
    so the rest pose of the limb below it cannot pull it; then the pose is rescored.
    """
    chain = objective.chain
    depth = chain.ancestors.sum(axis=1)
    decided = np.ones(len(chain.lo), bool)
    decided[active] = False
    above = chain.ancestors[objective.bone_parents] > 0  # (B, J): the joints above bone b
    for j in sorted(active, key=lambda k: depth[k]):
        decided[j] = True
        visible = ~(above & ~decided[None, :]).any(axis=1)
        objective.grow_joint(j, angle_grid(chain, objective, j, step), visible)
    objective.set_state(objective.theta, objective.placement)


# --- joints ----------------------------------------------------------------------------------


def _coarse_scan(objective: Objective, tree: Tree, j: int) -> None:
    """A joint with one active child is scanned together with it (a limb folding at the
    child) on a 20-degree grid; any other joint alone on a 15-degree grid."""
    chain = objective.chain
    child = [c for p, c in tree.pairs if p == j]
    if child:
        grid_j, grid_c = (
            angle_grid(chain, objective, j, 20.0),
            angle_grid(chain, objective, child[0], 20.0),
        )
        objective.scan_pair(j, child[0], grid_j, grid_c)
    else:
        deltas = angle_grid(chain, objective, j, 15.0)
        objective.scan_joint(j, deltas[deltas != 0])
    _line_search(objective, j, first_step=7.5)


def _line_search(objective: Objective, j: int, *, first_step: float) -> None:
    """Steps of +-step on joint j, halving the step after a failure, down to 0.75 deg."""
    chain = objective.chain
    step = math.radians(first_step)
    while step >= math.radians(0.75):
        current = objective.theta[j]
        lo, hi = chain.lo[j] - current, chain.hi[j] - current
        deltas = np.array([d for d in (step, -step) if lo - 1e-12 <= d <= hi + 1e-12])
        if deltas.size == 0 or not objective.scan_joint(j, deltas):
            step /= 2


def _global_search(objective: Objective, tree: Tree, j: int, *, first_step: float) -> None:
    """Steps of +-step on joint j's angle in the picture (its active children turned back
    by the same), halving the step after a failure, down to 0.75 deg."""
    chain = objective.chain
    kids = np.array([k for k in tree.active if chain.parents[k] == j], int)
    step = math.radians(first_step)
    while step >= math.radians(0.75):
        lo, hi = chain.lo[j] - objective.theta[j], chain.hi[j] - objective.theta[j]
        deltas = np.array([d for d in (step, -step) if lo - 1e-12 <= d <= hi + 1e-12])
        if deltas.size == 0 or not objective.scan_global(j, kids, deltas):
            step /= 2


def _reach_uncovered(objective: Objective, tree: Tree, j: int, c: int) -> None:
    """Swing the pair j -> c so that its chain's tip reaches an uncovered blob.

    Two-link inverse kinematics (both bends) aims the tip at the far end of every
    uncovered blob within reach; the best proposal is refined below c and kept if it
    beats the current pose. This finds a leg the sweeps left on top of another one.
    """
    chain = objective.chain
    end = tip(chain, c)
    positions = chain.positions(objective.theta)
    pj, pc, pe = positions[j], positions[c], positions[end]
    l1, l2 = float(np.linalg.norm(pc - pj)), float(np.linalg.norm(pe - pc))
    if l1 < 1e-9 or l2 < 1e-9:
        return
    # opening cuts the thin uncovered slivers along outlines that join unrelated blobs
    missing = cv2.morphologyEx(objective.uncovered_without(j), cv2.MORPH_OPEN, _KERNEL)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(missing, connectivity=8)
    min_area = max(4, int(0.005 * objective.canvas.area))
    proposals = []
    for label in range(1, count):
        if stats[label, cv2.CC_STAT_AREA] < min_area:
            continue
        ys, xs = np.nonzero(labels == label)
        points = objective.canvas_to_model(np.stack([xs, ys], axis=1).astype(float))
        reach = np.linalg.norm(points - pj, axis=1)
        inside = reach <= l1 + l2
        if inside.any():
            target = points[inside][np.argmax(reach[inside])]
            proposals += two_link_ik(pj, pc, pe, target, l1, l2)
    best = None
    for dj, dc in proposals:
        theta = objective.theta.copy()
        theta[j] += dj
        theta[c] += dc
        if chain.lo[j] <= theta[j] <= chain.hi[j] and chain.lo[c] <= theta[c] <= chain.hi[c]:
            score = objective.evaluate(theta, objective.placement)
            if best is None or score > best[0]:
                best = (score, theta)
    if best is not None:
        _tentatively(objective, best[1], [k for k in tree.active if chain.ancestors[k, c] > 0])


def _restart_pair(objective: Objective, tree: Tree, rng: np.random.Generator) -> None:
    """Re-scan a random joint pair on a jittered 20-degree grid with the rest fitted.

    The best grid point is refined (the pair and the joints below it) and kept only if
    it beats the current pose: a limb left on top of another one gets a second chance
    now that the other limbs cover their own parts of the silhouette.
    """
    if not tree.pairs:
        raise BudgetExhausted
    chain = objective.chain
    j, c = tree.pairs[int(rng.integers(len(tree.pairs)))]
    jitter = rng.uniform(-10.0, 10.0, size=2)
    saved = (objective.score, objective.theta.copy(), objective.placement)
    objective.scan_pair(
        j,
        c,
        angle_grid(chain, objective, j, 20.0, jitter[0]),
        angle_grid(chain, objective, c, 20.0, jitter[1]),
        force=True,
    )
    for k in [k for k in tree.active if chain.ancestors[k, j] > 0]:
        _line_search(objective, k, first_step=6.0)
    if objective.score <= saved[0]:
        objective.set_state(saved[1], saved[2], saved[0])


def _tentatively(objective: Objective, theta: np.ndarray, refine: list[int]) -> None:
    """Move to ``theta``, refine the joints ``refine``; go back unless the score improved."""
    saved = (objective.score, objective.theta.copy(), objective.placement)
    objective.set_state(theta, objective.placement)
    for k in refine:
        _line_search(objective, k, first_step=8.0)
    if objective.score <= saved[0]:
        objective.set_state(saved[1], saved[2], saved[0])

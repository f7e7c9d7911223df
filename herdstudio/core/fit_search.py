"""The search strategies of ``fitting``: the default local search and the report's random one.

Both drive an ``Objective`` (which counts every IoU evaluation and raises
``BudgetExhausted`` when the budget is spent; the caller keeps the best state seen).
See ``fitting`` for the order of the default search's phases and why it stays near rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from herdstudio.core.fit_objective import BudgetExhausted, Objective
from herdstudio.core.kinematics import Placement, PlanarChain

_KERNEL = np.ones((3, 3), np.uint8)


@dataclass(frozen=True)
class _Tree:
    """The joints the search turns and how they chain.

    ``pairs`` are (joint, its only active child); ``chains`` are the pairs that start a
    limb, neck or tail (joint, child, tip), the tip being the chain's last joint.
    """

    active: list[int]
    pairs: list[tuple[int, int]]
    chains: list[tuple[int, int, int]]
    loose: list[int]
    trunk: np.ndarray

    @classmethod
    def of(cls, chain: PlanarChain, active: list[int], bone_parents: np.ndarray) -> _Tree:
        """``loose``: joints hanging from the rigid trunk that start no chain; ``trunk``:
        the drawn bones only the root moves (indices into the objective's bones)."""
        children = {j: [k for k in active if chain.parents[k] == j] for j in active}
        pairs = [(j, children[j][0]) for j in active if len(children[j]) == 1]
        inner = {c for _, c in pairs}
        chains = [(j, c, _tip(chain, c)) for j, c in pairs if j not in inner]
        movers = np.zeros(len(chain.lo), bool)
        movers[active] = True
        movers[0] = False
        above = chain.ancestors * movers[None, :]  # (J, J): active non-root joints above
        starts = {j for j, _, _ in chains}
        loose = [
            j for j in active
            if j != 0 and j not in starts and above[chain.parents[j]].sum() == 0
        ]
        trunk = np.flatnonzero(above[bone_parents].sum(axis=1) == 0)
        return cls(active, pairs, chains, loose, trunk)


def _tip(chain: PlanarChain, joint: int) -> int:
    """The end of the single-child path below ``joint``."""
    while True:
        below = np.flatnonzero(chain.parents == joint)
        if len(below) != 1:
            return joint
        joint = int(below[0])


def search_random(
    objective: Objective, starts: list[Placement], active: list[int], rng: np.random.Generator
) -> None:
    """The report's search: random angles for all joints at once; the best IoU is kept."""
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
) -> None:
    """Grown start hypotheses, the two best refined, sweeps, a joint polish, restarts.

    ``local`` (a refit from a given pose) skips the hypotheses, the growing and the
    coarse scans: only shrinking steps around the given pose.
    """
    tree = _Tree.of(objective.chain, active, objective.bone_parents)
    if local:
        theta0 = np.zeros(len(objective.chain.lo))
        objective.set_state(theta0, max(starts, key=lambda p: objective.evaluate(theta0, p)))
        _placement_search(objective, tree, coarse=False)
        for step in (4.0, 2.0, 1.0):
            _sweep(objective, tree, step, reach=False)
        while True:
            _restart_pair(objective, tree, rng)
    finalists = []
    for score, theta, placement in _start_candidates(objective, starts, tree)[:2]:
        objective.set_state(theta, placement, score)
        for j in active:
            _coarse_scan(objective, tree, j)
        _placement_search(objective, tree, coarse=False)
        _sweep(objective, tree, 6.0, reach=True)
        finalists.append((objective.score, objective.theta.copy(), objective.placement))
    objective.set_state(*max(finalists, key=lambda c: c[0])[1:])
    for step in (3.0, 1.5):
        _sweep(objective, tree, step, reach=True)
    _polish(objective, tree, rng, evaluations=objective.budget // 8)
    while True:
        _restart_pair(objective, tree, rng)


def settle_limbs(objective: Objective, theta: np.ndarray, placement: Placement) -> np.ndarray:
    """Put back at rest every limb whose fitted pose the silhouette does not support.

    A limb (a mirror-paired joint under the unpaired trunk, with everything below it) is
    unsupported when less than 40% of its pixels outside the trunk lie on the silhouette,
    or when it is tucked into the trunk (under 30% outside) though at rest it hangs out:
    its bending then only hid false positives (folded against or into the body, the
    report's Fig. 9), and the plausible answer is the rest pose, not a folded one.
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


def _sweep(objective: Objective, tree: _Tree, step: float, *, reach: bool) -> None:
    """One pass root to leaves (picture-plane then local steps), limb reaching, placement."""
    for j in tree.active:
        _global_search(objective, tree, j, first_step=step)
        _line_search(objective, j, first_step=step)
    if reach:
        for j, c in tree.pairs:
            _reach_uncovered(objective, tree, j, c)
    _placement_search(objective, tree, coarse=False)


def _polish(objective: Objective, tree: _Tree, rng: np.random.Generator, *, evaluations: int):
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
        theta[active] = np.clip(theta[active] + step[: active.size], objective.chain.lo[active],
                                objective.chain.hi[active])
        p = objective.placement
        placement = Placement(p.tx + step[-3], p.ty + step[-2], p.scale * math.exp(step[-1]),
                              p.flip)
        if objective.try_state(theta, placement):
            sigma = min(sigma * 1.5, 4.0)
        else:
            sigma = max(sigma * 0.9, 0.05)


# --- the start: placement, body tilt, growing ------------------------------------------------


def _start_candidates(
    objective: Objective, starts: list[Placement], tree: _Tree
) -> list[tuple[float, np.ndarray, Placement]]:
    """Start hypotheses (both flips, each with its two best body tilts), each placed and
    grown from the root on a 20-degree grid; best first."""
    root_free = 0 in tree.active
    hypotheses = []
    for start in starts:
        if root_free:
            hypotheses += _scan_root(objective, start, keep=2)
        else:
            hypotheses.append((np.zeros(len(objective.chain.lo)), start))
    candidates = []
    for theta, placement in hypotheses:
        objective.set_state(theta, placement)
        _placement_search(objective, tree, coarse=True, planted=False)
        _grow(objective, tree.active, step=20.0)
        _placement_search(objective, tree, coarse=False)
        candidates.append((objective.score, objective.theta.copy(), objective.placement))
    return sorted(candidates, key=lambda c: -c[0])


def _scan_root(
    objective: Objective, start: Placement, *, keep: int
) -> list[tuple[np.ndarray, Placement]]:
    """The ``keep`` best whole-body tilts (10-degree grid, at most +-60, >= 25 apart).

    Each tilt is re-centred on the silhouette's centroid before it is scored, so that a
    body turned about the pelvis is not judged off-centre.
    """
    chain = objective.chain
    scored = []
    for angle in _grid(chain, objective, 0, 10.0, reach=60.0):
        theta = np.zeros(len(chain.lo))
        theta[0] = angle
        placement = objective.centred(theta, start)
        scored.append((objective.evaluate(theta, placement), theta, placement))
    chosen: list[tuple[float, np.ndarray, Placement]] = []
    for item in sorted(scored, key=lambda c: -c[0]):
        if all(abs(item[1][0] - c[1][0]) >= math.radians(25.0) for c in chosen):
            chosen.append(item)
        if len(chosen) == keep:
            break
    return [(theta, placement) for _, theta, placement in chosen]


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
        objective.grow_joint(j, _grid(chain, objective, j, step), visible)
    objective.set_state(objective.theta, objective.placement)


# --- placement -------------------------------------------------------------------------------


def _placement_search(
    objective: Objective, tree: _Tree, *, coarse: bool, planted: bool = True
) -> None:
    """Pattern search over translation, log-scale and the body tilt, shrinking steps.

    Every step is tried first with the chains' tips kept where they are in the picture
    (two-link IK on each limb, neck and tail: the body moves, the feet stay planted), then
    as a plain move: coordinate steps alone cannot shift a body whose legs already fit.
    """
    side = objective.canvas.target.shape[0]
    steps = np.array([0.06 * side, 0.06 * side, 0.08, math.radians(8.0)])
    if not coarse:
        steps /= 4
    dims = 4 if 0 in tree.active else 3
    floor = np.array([0.5, 0.5, 0.005, math.radians(0.5)])
    while np.any(steps[:dims] > floor[:dims]):
        improved = False
        for d in range(dims):
            if steps[d] <= floor[d]:
                continue
            for sign in (1.0, -1.0):
                moved = _moved(objective, tree, d, sign * steps[d])
                if moved is None:
                    continue
                theta, placement = moved
                bent = _planted(objective, theta, placement, tree.chains) if planted else None
                if (bent is not None and objective.try_state(bent, placement)) or (
                    objective.try_state(theta, placement)
                ):
                    improved = True
                    break
        if not improved:
            steps /= 2


def _moved(
    objective: Objective, tree: _Tree, dim: int, delta: float
) -> tuple[np.ndarray, Placement] | None:
    """(theta, placement) after moving tx, ty, log-scale or the root angle (dim 0-3).

    Scaling and tilting pivot about the trunk's centroid (not the pelvis), and a tilt
    counter-turns the loose joints hanging from the trunk (ears...) so they keep their
    direction in the picture: the moves stay as independent of each other as possible.
    """
    p, theta = objective.placement, objective.theta.copy()
    if dim == 0:
        return theta, Placement(p.tx + delta, p.ty, p.scale, p.flip)
    if dim == 1:
        return theta, Placement(p.tx, p.ty + delta, p.scale, p.flip)
    scale = p.scale * math.exp(delta) if dim == 2 else p.scale
    if dim == 3:
        theta[0] += delta
        theta[tree.loose] -= delta
        if not objective.chain.lo[0] <= theta[0] <= objective.chain.hi[0]:
            return None
    before = _trunk_centre(objective, objective.theta, tree)
    pivot = p.apply(before)
    after = _trunk_centre(objective, theta, tree)
    f = -scale if p.flip else scale
    return theta, Placement(pivot[0] - f * after[0], pivot[1] + scale * after[1], scale, p.flip)


def _trunk_centre(objective: Objective, theta: np.ndarray, tree: _Tree) -> np.ndarray:
    """Model-2D area centroid of the trunk's bone ellipses for angles ``theta``."""
    polys = objective.model_polygons(theta, objective.placement.scale)[tree.trunk]
    areas = objective.bone_areas[tree.trunk]
    return (polys.mean(axis=1) * areas[:, None]).sum(axis=0) / max(areas.sum(), 1e-12)


def _planted(
    objective: Objective, theta: np.ndarray, placement: Placement, chains
) -> np.ndarray:
    """``theta`` with each chain re-bent (two-link IK) so its tip stays where it was drawn.

    Vectorised over the chains; of the two bends the one nearer the current pose is used,
    and a chain whose solution leaves its limits keeps its angles.
    """
    if not chains:
        return theta
    chain = objective.chain
    j, c, tip = (np.array(column) for column in zip(*chains, strict=True))
    drawn = objective.placement.apply(chain.positions(objective.theta)[tip])
    f = -placement.scale if placement.flip else placement.scale
    target = np.stack(
        [(drawn[:, 0] - placement.tx) / f, (placement.ty - drawn[:, 1]) / placement.scale], 1
    )
    positions = chain.positions(theta)
    pj, pc, pe = positions[j], positions[c], positions[tip]
    l1 = np.linalg.norm(pc - pj, axis=1)
    l2 = np.linalg.norm(pe - pc, axis=1)
    offset = target - pj
    d = np.clip(np.linalg.norm(offset, axis=1), np.abs(l1 - l2) + 1e-9, l1 + l2 - 1e-9)
    cos_bend = (l1**2 + d**2 - l2**2) / np.maximum(2 * l1 * d, 1e-12)
    bend = np.arccos(np.clip(cos_bend, -1.0, 1.0))
    base = np.arctan2(offset[:, 1], offset[:, 0])
    a1 = np.arctan2(pc[:, 1] - pj[:, 1], pc[:, 0] - pj[:, 0])
    a2 = np.arctan2(pe[:, 1] - pc[:, 1], pe[:, 0] - pc[:, 0])
    best_dj = best_dc = None
    for sign in (1.0, -1.0):
        new1 = base + sign * bend
        elbow = pj + l1[:, None] * np.stack([np.cos(new1), np.sin(new1)], 1)
        new2 = np.arctan2(target[:, 1] - elbow[:, 1], target[:, 0] - elbow[:, 0])
        dj = _wrap(new1 - a1)
        dc = _wrap(new2 - a2 - dj)
        if best_dj is None:
            best_dj, best_dc = dj, dc
        else:
            nearer = np.abs(dj) + np.abs(dc) < np.abs(best_dj) + np.abs(best_dc)
            best_dj, best_dc = np.where(nearer, dj, best_dj), np.where(nearer, dc, best_dc)
    tj, tc = theta[j] + best_dj, theta[c] + best_dc
    ok = (l1 > 1e-9) & (l2 > 1e-9)
    ok &= (chain.lo[j] <= tj) & (tj <= chain.hi[j]) & (chain.lo[c] <= tc) & (tc <= chain.hi[c])
    out = theta.copy()
    out[j[ok]], out[c[ok]] = tj[ok], tc[ok]
    return out


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi


# --- joints ----------------------------------------------------------------------------------


def _grid(
    chain: PlanarChain,
    objective: Objective,
    j: int,
    step: float,
    jitter: float = 0.0,
    *,
    reach: float = 90.0,
) -> np.ndarray:
    """Deltas for joint j on a ``step``-degree grid over its range (at most ``reach`` away).

    Without jitter the grid holds 0 (the current angle); ``jitter`` (degrees) shifts it.
    """
    current = objective.theta[j]
    lo = max(chain.lo[j] - current, -math.radians(reach))
    hi = min(chain.hi[j] - current, math.radians(reach))
    step_r, shift = math.radians(step), math.radians(jitter)
    k = np.arange(
        math.ceil((lo - shift) / step_r - 1e-9), math.floor((hi - shift) / step_r + 1e-9) + 1
    )
    return shift + k * step_r


def _coarse_scan(objective: Objective, tree: _Tree, j: int) -> None:
    """A joint with one active child is scanned together with it (a limb folding at the
    child) on a 20-degree grid; any other joint alone on a 15-degree grid."""
    chain = objective.chain
    child = [c for p, c in tree.pairs if p == j]
    if child:
        grid_j, grid_c = _grid(chain, objective, j, 20.0), _grid(chain, objective, child[0], 20.0)
        objective.scan_pair(j, child[0], grid_j, grid_c)
    else:
        deltas = _grid(chain, objective, j, 15.0)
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


def _global_search(objective: Objective, tree: _Tree, j: int, *, first_step: float) -> None:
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


def _pair_search(objective: Objective, j: int, c: int, *, first_step: float) -> None:
    """A 3x3 pattern on joint j and its child c (every combination of -step, 0, +step),
    halving the step after a failure: the coupled moves (j one way, c back) follow the
    valleys where turning a thigh is undone by the shin, which single steps cannot."""
    chain = objective.chain
    step = math.radians(first_step)
    while step >= math.radians(0.75):
        deltas = []
        for k in (j, c):
            lo, hi = chain.lo[k] - objective.theta[k], chain.hi[k] - objective.theta[k]
            deltas.append(np.array([d for d in (-step, 0.0, step) if lo - 1e-12 <= d <= hi + 1e-12]))
        if not objective.scan_pair(j, c, deltas[0], deltas[1]):
            step /= 2


def _reach_uncovered(objective: Objective, tree: _Tree, j: int, c: int) -> None:
    """Swing the pair j -> c so that its chain's tip reaches an uncovered blob.

    Two-link inverse kinematics (both bends) aims the tip at the far end of every
    uncovered blob within reach; the best proposal is refined below c and kept if it
    beats the current pose. This finds a leg the sweeps left on top of another one.
    """
    chain = objective.chain
    tip = _tip(chain, c)
    positions = chain.positions(objective.theta)
    pj, pc, pe = positions[j], positions[c], positions[tip]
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


def _restart_pair(objective: Objective, tree: _Tree, rng: np.random.Generator) -> None:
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
        j, c, _grid(chain, objective, j, 20.0, jitter[0]),
        _grid(chain, objective, c, 20.0, jitter[1]), force=True,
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


def two_link_ik(pj, pc, pe, target, l1: float, l2: float) -> list[tuple[float, float]]:
    """Angle changes (dj, dc) of joints j and c putting the tip pe on ``target``.

    The chain is j -> c (length l1) -> tip (length l2, the bones below c kept rigid);
    both bends are returned. An unreachable target is approached as near as possible.
    """
    jx, jy = float(pj[0]), float(pj[1])
    ox, oy = float(target[0]) - jx, float(target[1]) - jy
    d = min(max(math.hypot(ox, oy), abs(l1 - l2) + 1e-9), l1 + l2 - 1e-9)
    base = math.atan2(oy, ox)
    bend = math.acos(min(1.0, max(-1.0, (l1 * l1 + d * d - l2 * l2) / (2 * l1 * d))))
    a1 = math.atan2(float(pc[1]) - jy, float(pc[0]) - jx)
    a2 = math.atan2(float(pe[1] - pc[1]), float(pe[0] - pc[0]))
    out = []
    for sign in (1.0, -1.0):
        new1 = base + sign * bend
        ex, ey = jx + l1 * math.cos(new1), jy + l1 * math.sin(new1)
        new2 = math.atan2(float(target[1]) - ey, float(target[0]) - ex)
        dj = math.remainder(new1 - a1, 2 * math.pi)
        dc = math.remainder(new2 - a2 - dj, 2 * math.pi)
        out.append((dj, dc))
    return out

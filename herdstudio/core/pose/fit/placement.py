"""Placement moves of the fit: body tilt hypotheses, pattern search with planted feet.

Shared with ``fit.search``: ``Tree`` (how the free joints chain into limbs, neck and
tail) and ``two_link_ik`` (turn two joints so a chain's tip lands on a point).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from herdstudio.core.pose.fit.objective import Objective
from herdstudio.core.pose.kinematics import Placement
from herdstudio.core.pose.planar import PlanarChain


@dataclass(frozen=True)
class Tree:
    """The joints the search turns and how they chain.

    ``pairs`` are (joint, its only active child); ``chains`` are the pairs that start a
    limb, neck or tail (joint, child, tip), the tip being the chain's last joint.

    Attributes
    ----------
    active : list of int
        The joints the search turns.
    pairs : list of (int, int)
    chains : list of (int, int, int)
    loose : list of int
        Active joints hanging from the rigid trunk that start no chain (ears...).
    trunk : (T,) int ndarray
        Indices into the objective's drawn bones that only the root moves.
    """

    active: list[int]
    pairs: list[tuple[int, int]]
    chains: list[tuple[int, int, int]]
    loose: list[int]
    trunk: np.ndarray

    @classmethod
    def of(cls, chain: PlanarChain, active: list[int], bone_parents: np.ndarray) -> Tree:
        """``loose``: joints hanging from the rigid trunk that start no chain; ``trunk``:
        the drawn bones only the root moves (indices into the objective's bones).

        Parameters
        ----------
        chain : PlanarChain
        active : list of int
            The joints the search turns, parents first.
        bone_parents : (B,) int ndarray
            The parent joint of each drawn bone (``Objective.bone_parents``).

        Returns
        -------
        Tree
        """
        children = {j: [k for k in active if chain.parents[k] == j] for j in active}
        pairs = [(j, children[j][0]) for j in active if len(children[j]) == 1]
        inner = {c for _, c in pairs}
        chains = [(j, c, tip(chain, c)) for j, c in pairs if j not in inner]
        movers = np.zeros(len(chain.lo), bool)
        movers[active] = True
        movers[0] = False
        above = chain.ancestors * movers[None, :]  # (J, J): active non-root joints above
        starts = {j for j, _, _ in chains}
        loose = [
            j for j in active if j != 0 and j not in starts and above[chain.parents[j]].sum() == 0
        ]
        trunk = np.flatnonzero(above[bone_parents].sum(axis=1) == 0)
        return cls(active, pairs, chains, loose, trunk)


def angle_grid(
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

    Parameters
    ----------
    chain : PlanarChain
        Its limits ``lo``/``hi`` bound the grid.
    objective : Objective
        Its current ``theta[j]`` is the grid's origin.
    j : int
        Joint index.
    step, jitter, reach : float
        Degrees.

    Returns
    -------
    (K,) float ndarray
        Angle changes in radians, ascending; empty if no grid point lies in range.
    """
    current = objective.theta[j]
    lo = max(chain.lo[j] - current, -math.radians(reach))
    hi = min(chain.hi[j] - current, math.radians(reach))
    step_r, shift = math.radians(step), math.radians(jitter)
    k = np.arange(
        math.ceil((lo - shift) / step_r - 1e-9), math.floor((hi - shift) / step_r + 1e-9) + 1
    )
    return shift + k * step_r


def tip(chain: PlanarChain, joint: int) -> int:
    """The end of the single-child path below ``joint``.

    Parameters
    ----------
    chain : PlanarChain
    joint : int

    Returns
    -------
    int
        The first joint at or below ``joint`` with no child or several; ``joint`` itself
        when it branches.
    """
    while True:
        below = np.flatnonzero(chain.parents == joint)
        if len(below) != 1:
            return joint
        joint = int(below[0])


def scan_root(
    objective: Objective, start: Placement, *, keep: int
) -> list[tuple[np.ndarray, Placement]]:
    """The ``keep`` best whole-body tilts (10-degree grid, at most +-60, >= 25 apart).

    Each tilt is re-centred on the silhouette's centroid before it is scored, so that a
    body turned about the pelvis is not judged off-centre.

    Parameters
    ----------
    objective : Objective
        Every tilt scored counts against its budget.
    start : Placement
        On the working canvas; its scale and flip are kept.
    keep : int

    Returns
    -------
    list of ((J,) float ndarray, Placement)
        At most ``keep`` (theta, placement), best first; theta is 0 but for the root angle.

    Raises
    ------
    BudgetExhausted
        The budget ran out.
    """
    chain = objective.chain
    scored = []
    for angle in angle_grid(chain, objective, 0, 10.0, reach=60.0):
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


def placement_search(
    objective: Objective, tree: Tree, *, coarse: bool, planted: bool = True
) -> None:
    """Pattern search over translation, log-scale and the body tilt, shrinking steps.

    Every step is tried first with the chains' tips kept where they are in the picture
    (two-link IK on each limb, neck and tail: the body moves, the feet stay planted), then
    as a plain move: coordinate steps alone cannot shift a body whose legs already fit.

    Parameters
    ----------
    objective : Objective
        Moved from its current state; a better state becomes current.
    tree : Tree
        The body tilt is searched only when the root is active.
    coarse : bool
        Start from steps four times larger: 6% of the canvas height, 0.08 in log-scale,
        8 degrees.
    planted : bool
        Try each step with the chains' tips kept first.

    Raises
    ------
    BudgetExhausted
        The budget ran out.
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
    objective: Objective, tree: Tree, dim: int, delta: float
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


def _trunk_centre(objective: Objective, theta: np.ndarray, tree: Tree) -> np.ndarray:
    """Model-2D area centroid of the trunk's bone ellipses for angles ``theta``."""
    polys = objective.model_polygons(theta, objective.placement.scale)[tree.trunk]
    areas = objective.bone_areas[tree.trunk]
    return (polys.mean(axis=1) * areas[:, None]).sum(axis=0) / max(areas.sum(), 1e-12)


def _planted(objective: Objective, theta: np.ndarray, placement: Placement, chains) -> np.ndarray:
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


def two_link_ik(pj, pc, pe, target, l1: float, l2: float) -> list[tuple[float, float]]:
    """Angle changes (dj, dc) of joints j and c putting the tip pe on ``target``.

    The chain is j -> c (length l1) -> tip (length l2, the bones below c kept rigid);
    both bends are returned. An unreachable target is approached as near as possible.

    Parameters
    ----------
    pj, pc, pe : (2,) float array_like
        Model-2D positions of j, c and the tip.
    target : (2,) float array_like
        Model 2-D.
    l1, l2 : float
        |pc - pj| and |pe - pc|; both must be positive.

    Returns
    -------
    list of (float, float)
        Two (dj, dc) in radians, each in [-pi, pi]: dc is c's change on top of dj.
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

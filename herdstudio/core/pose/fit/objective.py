"""The fitting objective on a working canvas: IoU minus the plausibility penalties.

``Objective`` holds the current in-plane angles and canvas placement, renders candidate
poses incrementally (when one joint turns, the bones that do not move are drawn once
and reused) and counts every IoU evaluation against the budget. See ``fitting`` for
what the penalties are and why.
"""

from __future__ import annotations

import cv2
import numpy as np

from herdstudio.core.errors import FitError
from herdstudio.core.pose.kinematics import Placement
from herdstudio.core.pose.outline import bone_ellipses
from herdstudio.core.pose.planar import PlanarChain
from herdstudio.core.pose.render import SHIFT, UNIT_CIRCLE, WorkingCanvas, ellipse_polygons
from herdstudio.core.project.model import Progress

OVERLAP_TOLERANCE = 0.03  # limb-on-trunk overlap (share of |S|) beyond rest, free of penalty
PROGRESS_EVERY = 100
AA_INSET = 0.75  # pixels the anti-aliased fill adds around a polygon


class BudgetExhausted(Exception):
    """Internal: the IoU-evaluation budget is used up (the search stops, keeps its best)."""


class Objective:
    """Scores poses of one chain on one canvas; keeps the current and the best state.

    Bones are drawn in two layers, the trunk (bones with no mirror partner above them:
    body, neck, head, tail) and the limbs (mirror-paired bones and what hangs from them),
    so that the overlap of limbs with the trunk can be measured at every evaluation.

    Parameters
    ----------
    chain : PlanarChain
        The pose parameterisation; ``use_chain`` swaps it for another base pose.
    canvas : WorkingCanvas
        The silhouette to score against.
    budget : int
        IoU evaluations; the one past it raises ``BudgetExhausted``.
    progress : callable ``(done, total) -> None`` or None
        Called every ``PROGRESS_EVERY`` evaluations; may raise ``Cancelled``.
    rest_weight, overlap_weight : float
        As for ``fitting.fit_pose``.

    Attributes
    ----------
    theta : (J,) float ndarray
        The current in-plane angles (radians, on top of the chain's base pose).
    placement : Placement
        The current placement, on the canvas.
    score : float
        The current state's score, -inf until it is scored.
    evaluations : int
    best_theta, best_placement, best_chain, best_score, best_iou
        The best state evaluated so far (by score, or by IoU where asked).

    Raises
    ------
    FitError
        The template draws nothing (every bone has width 0).
    """

    def __init__(
        self,
        chain: PlanarChain,
        canvas: WorkingCanvas,
        *,
        budget: int,
        progress: Progress | None,
        rest_weight: float,
        overlap_weight: float,
    ):
        self.chain, self.canvas = chain, canvas
        self.budget, self.progress = budget, progress
        self.rest_weight, self.overlap_weight = rest_weight, overlap_weight
        template = chain.template
        n = len(template.names)
        _, axes, _ = bone_ellipses(template, chain.positions(np.zeros(n)))
        self.bones = np.flatnonzero(axes[:, 1] > 0)
        if self.bones.size == 0:
            raise FitError(f"template {template.name!r} draws nothing: every bone has width 0")
        self.bone_parents = template.parents[self.bones]
        self.bone_areas = np.pi * axes[self.bones, 0] * axes[self.bones, 1]
        self.is_limb = _limb_bones(template, self.bones)
        moved = chain.ancestors[self.bone_parents]  # (B, J): bone b moves with joint j
        self.moved = [np.flatnonzero(moved[:, j] > 0) for j in range(n)]
        self.static_bones = [np.flatnonzero(moved[:, j] == 0) for j in range(n)]
        # the pull towards rest is weighted by the share of the drawing each joint moves
        share = np.array([self.bone_areas[m].sum() for m in self.moved])
        self.rest_weights = rest_weight * share / self.bone_areas.sum()
        self._set_geometry(chain)
        shape = canvas.target.shape
        # the smooth (anti-aliased) IoU compares coverages, not thresholded pixels
        self.coverage = canvas.coverage if canvas.coverage is not None else canvas.target
        self.area = cv2.sumElems(self.coverage)[0] / 255.0
        moments = cv2.moments(self.coverage)
        self.target_centroid = (moments["m10"] / moments["m00"], moments["m01"] / moments["m00"])
        self._canvas_high = (np.array(shape[::-1], float) - 0.5) * (1 << SHIFT)
        self.trunk, self.limbs = np.zeros(shape, np.uint8), np.zeros(shape, np.uint8)
        self.static_trunk, self.static_limbs = np.zeros_like(self.trunk), np.zeros_like(self.trunk)
        self.union, self.scratch = np.zeros_like(self.trunk), np.zeros_like(self.trunk)
        self.evaluations = 0
        self.theta = np.zeros(n)
        self.placement = Placement(0.0, 0.0, 1.0)
        self.polys = self.model_polygons(self.theta, 1.0)
        self.score = -np.inf
        self.best_score = self.best_iou = -np.inf
        self.best_theta = self.theta.copy()
        self.best_placement = self.placement
        self.best_chain = chain
        self._overlap_unit = self._rest_overlap(template)

    # --- geometry ---------------------------------------------------------------------------

    def _set_geometry(self, chain: PlanarChain) -> None:
        """The bones' outlines at the chain's base pose (their projected lengths)."""
        self.chain = chain
        centres, axes, angles = bone_ellipses(
            chain.template, chain.positions(np.zeros(len(chain.lo)))
        )
        self.bone_angles0 = angles[self.bones]
        self.local_polys = axes[self.bones, None, :] * UNIT_CIRCLE[None, :, :]
        self.radii = np.linalg.norm(self.local_polys, axis=2)  # vertex to centre, model units
        self._inset_scale = -1.0
        self.tilt_pull = float(self.rest_weights @ chain.tilts**2)

    def use_chain(self, chain: PlanarChain, theta: np.ndarray | None = None) -> None:
        """Go on from another base pose of the same template (a tilt, ``fit.tilt``).

        ``theta`` (default: the base) becomes current, unscored until ``set_state``.

        Parameters
        ----------
        chain : PlanarChain
            Of the same template and axis.
        theta : (J,) float ndarray, optional
            Radians on top of ``chain``'s base pose.
        """
        self._set_geometry(chain)
        self.theta = np.zeros(len(chain.lo)) if theta is None else theta.copy()
        self.polys = self.model_polygons(self.theta, self.placement.scale)
        self.score = -np.inf

    def model_polygons(self, theta: np.ndarray, scale: float) -> np.ndarray:
        """(B, K, 2) model-2D polygons of the drawn bones for angles ``theta``.

        The polygons are inset by ``AA_INSET`` canvas pixels at ``scale``: the anti-aliased
        fill adds about that much outline, and the inset keeps the drawn area the ellipse's.

        Parameters
        ----------
        theta : (J,) float ndarray
            In-plane angles (radians) on top of the chain's base pose.
        scale : float
            Canvas pixels per model unit.

        Returns
        -------
        (B, K, 2) float ndarray
            B drawn bones, K points each, model 2-D.
        """
        positions = self.chain.positions(theta)
        turn = self.bone_angles0 + (self.chain.ancestors @ theta)[self.bone_parents]
        c, s = np.cos(turn)[:, None], np.sin(turn)[:, None]
        centres = 0.5 * (positions[self.bones] + positions[self.bone_parents])
        local = self._inset_local(scale)
        lx, ly = local[..., 0], local[..., 1]
        out = np.empty(local.shape)
        out[..., 0] = centres[:, 0:1] + lx * c - ly * s
        out[..., 1] = centres[:, 1:2] + lx * s + ly * c
        return out

    def _inset_local(self, scale: float) -> np.ndarray:
        if self._inset_scale != scale:
            factor = np.clip(1.0 - AA_INSET / np.maximum(self.radii * scale, 1e-9), 0.0, 1.0)
            self._inset_cache = self.local_polys * factor[..., None]
            self._inset_scale = scale
        return self._inset_cache

    def _draw(
        self,
        ids: np.ndarray,
        polys: np.ndarray,
        placement: Placement,
        trunk: np.ndarray,
        limbs: np.ndarray,
    ) -> float:
        """Draw bones ``ids`` (polygons ``polys``) into their layers; area off the canvas."""
        if len(ids) == 0:
            return 0.0
        points, fixed = self._to_fixed(polys, placement)
        return self._fill(ids, points, fixed, placement, trunk, limbs)

    @staticmethod
    def _to_fixed(polys: np.ndarray, placement: Placement) -> tuple[np.ndarray, np.ndarray]:
        """(..., K, 2) model polygons to canvas points, float and OpenCV fixed-point."""
        unit = float(1 << SHIFT)
        f = -placement.scale if placement.flip else placement.scale
        gain = np.array([f * unit, -placement.scale * unit])
        points = polys * gain + np.array([placement.tx * unit, placement.ty * unit])
        return points, np.rint(points).astype(np.int32)

    def _fill(self, ids, points, fixed, placement, trunk, limbs) -> float:
        """Fill fixed-point polygons into their layers; the area that fell off the canvas."""
        is_limb = self.is_limb
        for k, poly in zip(ids, fixed, strict=True):
            cv2.fillConvexPoly(limbs if is_limb[k] else trunk, poly, 255, cv2.LINE_AA, SHIFT)
        x, y, w, h = cv2.boundingRect(fixed.reshape(-1, 2))
        low = -0.5 * (1 << SHIFT)
        high = self._canvas_high
        if min(x, y) >= low and x + w - 1 <= high[0] and y + h - 1 <= high[1]:
            return 0.0
        outside = ((points < low) | (points > high)).any(axis=2)
        return float(outside.mean(axis=1) @ self.bone_areas[ids]) * placement.scale**2

    def _rest_overlap(self, template) -> float:
        """Limb-on-trunk overlap of the rest pose, drawn at scale 1 (model units squared)."""
        rest = PlanarChain(template, self.chain.basis.axis)
        centres, axes, angles = bone_ellipses(template, rest.positions(np.zeros(len(rest.lo))))
        bones = self.bones
        polys = ellipse_polygons(centres[bones], axes[bones], angles[bones])
        scale = 0.45 * self.trunk.shape[0] / max(float(np.abs(polys).max()), 1e-9)
        centre = self.trunk.shape[0] / 2
        self.trunk[:] = 0
        self.limbs[:] = 0
        self._draw(
            np.arange(len(bones)), polys, Placement(centre, centre, scale), self.trunk, self.limbs
        )
        cv2.min(self.trunk, self.limbs, dst=self.scratch)
        return cv2.sumElems(self.scratch)[0] / 255.0 / scale**2

    # --- scoring ----------------------------------------------------------------------------

    def _count(self) -> None:
        if self.evaluations >= self.budget:
            raise BudgetExhausted
        self.evaluations += 1
        if self.progress is not None and self.evaluations % PROGRESS_EVERY == 0:
            self.progress(self.evaluations, self.budget)

    def _measure(self, trunk, limbs, off_canvas: float, theta, placement) -> tuple[float, float]:
        """(score, iou) of the two rendered layers; one IoU evaluation.

        Area drawn off the canvas counts as false positives (it is not lost, just unseen).
        """
        self._count()
        target, area = self.coverage, self.area
        cv2.min(trunk, limbs, dst=self.scratch)
        overlap = cv2.sumElems(self.scratch)[0] / 255.0
        cv2.max(trunk, limbs, dst=self.union)
        drawn = cv2.sumElems(self.union)[0] / 255.0
        cv2.min(self.union, target, dst=self.scratch)
        inter = cv2.sumElems(self.scratch)[0] / 255.0
        union = drawn + area - inter + off_canvas
        value = inter / union if union else 0.0
        allowed = self._overlap_unit * placement.scale**2 + OVERLAP_TOLERANCE * area
        excess = max(0.0, overlap - allowed) / area
        angles = self.chain.base_angles + theta
        pull = float(self.rest_weights @ (angles * angles)) + self.tilt_pull
        score = value - pull - self.overlap_weight * excess
        return score, value

    def _consider_best(self, score, value, theta, placement, by: str) -> None:
        key = value if by == "iou" else score
        best = self.best_iou if by == "iou" else self.best_score
        if key > best:
            self.best_score, self.best_iou = score, value
            self.best_theta, self.best_placement = theta.copy(), placement
            self.best_chain = self.chain

    def evaluate(self, theta: np.ndarray, placement: Placement, *, by: str = "score") -> float:
        """Score (or IoU, ``by="iou"``) of a full pose; the best so far is remembered.

        Parameters
        ----------
        theta : (J,) float ndarray
            As for ``model_polygons``.
        placement : Placement
            On the canvas.
        by : {"score", "iou"}
            What is returned and what the best so far is judged by.

        Returns
        -------
        float
            The IoU in [0, 1], or the score: IoU less the pull towards rest and the fold
            penalty.

        Raises
        ------
        BudgetExhausted
            The budget is spent (this evaluation is not made).
        """
        self.trunk[:] = 0
        self.limbs[:] = 0
        polys = self.model_polygons(theta, placement.scale)
        off = self._draw(np.arange(len(self.bones)), polys, placement, self.trunk, self.limbs)
        score, value = self._measure(self.trunk, self.limbs, off, theta, placement)
        self._consider_best(score, value, theta, placement, by)
        return value if by == "iou" else score

    def centred(self, theta: np.ndarray, placement: Placement) -> Placement:
        """``placement`` moved so that the drawn bones' centroid lies on the silhouette's.

        Parameters
        ----------
        theta, placement
            As for ``evaluate``; not an evaluation.

        Returns
        -------
        Placement
            The same scale and flip.
        """
        polys = self.model_polygons(theta, placement.scale)
        centre = (polys.mean(axis=1) * self.bone_areas[:, None]).sum(0) / self.bone_areas.sum()
        f = -placement.scale if placement.flip else placement.scale
        x, y = self.target_centroid
        return Placement(
            x - f * centre[0], y + placement.scale * centre[1], placement.scale, placement.flip
        )

    def set_state(self, theta: np.ndarray, placement: Placement, score: float | None = None):
        """Make (theta, placement) current; scores it unless ``score`` is given.

        Parameters
        ----------
        theta, placement
            As for ``evaluate``.
        score : float, optional
            The state's known score; without it one evaluation is spent.

        Raises
        ------
        BudgetExhausted
            As for ``evaluate``.
        """
        self.theta, self.placement = theta.copy(), placement
        self.polys = self.model_polygons(self.theta, placement.scale)
        self.score = self.evaluate(self.theta, placement) if score is None else score

    def try_state(self, theta: np.ndarray, placement: Placement) -> bool:
        """Score (theta, placement); make it current if it beats the current score.

        Parameters
        ----------
        theta, placement
            As for ``evaluate``.

        Returns
        -------
        bool
            Whether it became current.

        Raises
        ------
        BudgetExhausted
            As for ``evaluate``.
        """
        score = self.evaluate(theta, placement)
        if score > self.score:
            self.set_state(theta, placement, score)
            return True
        return False

    def _prepare_static(self, j: int) -> float:
        """Draw the bones that joint j does not move; returns their off-canvas area."""
        self.static_trunk[:] = 0
        self.static_limbs[:] = 0
        ids = self.static_bones[j]
        return self._draw(
            ids, self.polys[ids], self.placement, self.static_trunk, self.static_limbs
        )

    def uncovered_without(self, j: int) -> np.ndarray:
        """Target pixels (uint8 0/255) not covered by the bones that joint j does not move.

        Parameters
        ----------
        j : int
            Joint index; the current state is drawn.

        Returns
        -------
        (S, S) uint8 ndarray
        """
        self._prepare_static(j)
        cv2.max(self.static_trunk, self.static_limbs, dst=self.union)
        drawn = np.where(self.union > 127, 255, 0).astype(np.uint8)
        return cv2.bitwise_and(self.canvas.target, cv2.bitwise_not(drawn))

    def canvas_to_model(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) canvas pixels to model-2D points under the current placement.

        Parameters
        ----------
        xy : (N, 2) float ndarray
            Canvas (x, y), y down.

        Returns
        -------
        (N, 2) float ndarray
            Model 2-D (u, v), v up.
        """
        p = self.placement
        f = -p.scale if p.flip else p.scale
        return np.stack([(xy[:, 0] - p.tx) / f, (p.ty - xy[:, 1]) / p.scale], axis=1)

    def _measure_moved(self, ids, polys, static_off, theta, fixed=None) -> tuple[float, float]:
        """Score the static layers plus the moved bones ``ids`` drawn as ``polys``.

        ``polys`` may come as (canvas points, fixed-point) already (see ``_to_fixed``).
        """
        np.copyto(self.trunk, self.static_trunk)
        np.copyto(self.limbs, self.static_limbs)
        if fixed is None:
            off = self._draw(ids, polys, self.placement, self.trunk, self.limbs)
        else:
            off = self._fill(ids, polys, fixed, self.placement, self.trunk, self.limbs)
        score, value = self._measure(
            self.trunk, self.limbs, static_off + off, theta, self.placement
        )
        self._consider_best(score, value, theta, self.placement, "score")
        return score, value

    def scan_joint(self, j: int, deltas: np.ndarray) -> bool:
        """Try turning joint j by each delta (only its subtree is redrawn); keep the best.

        Parameters
        ----------
        j : int
        deltas : (K,) float ndarray
            Angle changes, radians; the limits are not checked here.

        Returns
        -------
        bool
            Whether a delta beat the current score (and became current).

        Raises
        ------
        BudgetExhausted
            As for ``evaluate``.
        """
        moved = self.moved[j]
        if moved.size == 0 or len(deltas) == 0:
            return False
        static_off = self._prepare_static(j)
        pivot = self.chain.positions(self.theta)[j]
        turned = _turn_each(self.polys[moved] - pivot, np.asarray(deltas)) + pivot
        points, fixed = self._to_fixed(turned, self.placement)
        best_score, best_delta = self.score, None
        theta = self.theta.copy()
        for d, delta in enumerate(deltas):
            theta[j] = self.theta[j] + delta
            score, _ = self._measure_moved(moved, points[d], static_off, theta, fixed[d])
            if score > best_score:
                best_score, best_delta = score, delta
        if best_delta is None:
            return False
        theta[j] = self.theta[j] + best_delta
        self.set_state(theta, self.placement, best_score)
        return True

    def scan_global(self, j: int, kids: np.ndarray, deltas: np.ndarray) -> bool:
        """Turn joint j by each delta while its ``kids`` turn back by it; keep the best.

        This steps j's bones' angle in the picture (a "global" angle, report §3.1.1)
        instead of its local one: the bones below keep their directions and only shift,
        so a thigh can be corrected without swinging the whole leg off the silhouette.

        Parameters
        ----------
        j : int
        kids : (K,) int ndarray
            j's children; a child whose turn back would leave its limits keeps its angle.
        deltas : (D,) float ndarray
            As for ``scan_joint``.

        Returns
        -------
        bool
            As for ``scan_joint``.

        Raises
        ------
        BudgetExhausted
            As for ``evaluate``.
        """
        moved = self.moved[j]
        if moved.size == 0 or len(deltas) == 0:
            return False
        static_off = self._prepare_static(j)
        chain = self.chain
        best_score, best_theta = self.score, None
        for delta in deltas:
            theta = self.theta.copy()
            theta[j] += delta
            back = theta[kids] - delta
            ok = (chain.lo[kids] <= back) & (back <= chain.hi[kids])
            theta[kids[ok]] = back[ok]
            polys = self.model_polygons(theta, self.placement.scale)[moved]
            score, _ = self._measure_moved(moved, polys, static_off, theta)
            if score > best_score:
                best_score, best_theta = score, theta
        if best_theta is None:
            return False
        self.set_state(best_theta, self.placement, best_score)
        return True

    def limb_support(self, theta: np.ndarray, placement: Placement, j: int) -> tuple[int, ...]:
        """(drawn, outside the trunk, on the silhouette outside the trunk) pixel counts
        of the bones joint j moves: a coverage count for ``settle_limbs``, not an IoU
        evaluation (not counted against the budget).

        Parameters
        ----------
        theta, placement
            As for ``evaluate``.
        j : int

        Returns
        -------
        drawn, outside, on : int
            Canvas pixel counts.
        """
        polys = self.model_polygons(theta, placement.scale)
        limb, trunk = np.zeros_like(self.scratch), np.zeros_like(self.scratch)
        self._draw(self.moved[j], polys[self.moved[j]], placement, trunk, limb)
        np.maximum(limb, trunk, out=limb)  # the limb may hold trunk-layer bones too
        trunk[:] = 0
        body = np.flatnonzero(~self.is_limb)
        self._draw(body, polys[body], placement, trunk, trunk)
        drawn = limb > 127
        outside = drawn & (trunk <= 127)
        on = np.count_nonzero(outside & (self.canvas.target > 0))
        return int(np.count_nonzero(drawn)), int(np.count_nonzero(outside)), int(on)

    def grow_joint(self, j: int, deltas: np.ndarray, visible: np.ndarray) -> None:
        """Set joint j to the delta that scores best with only the ``visible`` bones drawn.

        Used to grow the skeleton from the root: the bones below j stay hidden so that
        their rest pose does not bias j's angle. These partial scores are not comparable
        with full ones, so the best-so-far is left alone and the state needs rescoring.

        Parameters
        ----------
        j : int
        deltas : (K,) float ndarray
            As for ``scan_joint``.
        visible : (B,) bool ndarray
            Per drawn bone, whether it is drawn.

        Raises
        ------
        BudgetExhausted
            As for ``evaluate`` (each delta is one evaluation).
        """
        moved = self.moved[j][visible[self.moved[j]]]
        static = self.static_bones[j][visible[self.static_bones[j]]]
        if moved.size == 0 or len(deltas) == 0:
            return
        self.static_trunk[:] = 0
        self.static_limbs[:] = 0
        static_off = self._draw(
            static, self.polys[static], self.placement, self.static_trunk, self.static_limbs
        )
        pivot = self.chain.positions(self.theta)[j]
        relative = self.polys[moved] - pivot
        theta = self.theta.copy()
        scores = []
        for delta in deltas:
            theta[j] = self.theta[j] + delta
            np.copyto(self.trunk, self.static_trunk)
            np.copyto(self.limbs, self.static_limbs)
            off = self._draw(
                moved, _turn(relative, delta) + pivot, self.placement, self.trunk, self.limbs
            )
            scores.append(
                self._measure(self.trunk, self.limbs, static_off + off, theta, self.placement)[0]
            )
        theta[j] = self.theta[j] + deltas[int(np.argmax(scores))]
        self.theta = theta
        self.polys = self.model_polygons(theta, self.placement.scale)
        self.score = -np.inf  # stale until set_state rescores it

    def scan_pair(
        self, j: int, c: int, deltas_j: np.ndarray, deltas_c: np.ndarray, *, force: bool = False
    ) -> bool:
        """Try every (delta_j, delta_c) for joint j and its child c (a limb folding at c).

        The best is kept if it beats the current score, or in any case with ``force``.

        Parameters
        ----------
        j, c : int
            A joint and its child.
        deltas_j, deltas_c : (K,) float ndarray
            As for ``scan_joint``; (0, 0) is skipped.
        force : bool

        Returns
        -------
        bool
            Whether a pair became current.

        Raises
        ------
        BudgetExhausted
            As for ``evaluate``.
        """
        moved = self.moved[j]
        static_off = self._prepare_static(j)
        positions = self.chain.positions(self.theta)
        pivot_j, pivot_c = positions[j], positions[c]
        inner = np.isin(moved, self.moved[c])  # bones below c turn about c first
        relative = self.polys[moved] - pivot_j
        below_c = self.polys[moved[inner]] - pivot_c
        best_score, best = (-np.inf if force else self.score), None
        theta = self.theta.copy()
        deltas_j = np.asarray(deltas_j, float)
        for dc in deltas_c:
            bent = relative.copy()
            bent[inner] = _turn(below_c, dc) + (pivot_c - pivot_j)
            points, fixed = self._to_fixed(_turn_each(bent, deltas_j) + pivot_j, self.placement)
            for d, dj in enumerate(deltas_j):
                if dj == 0 and dc == 0:
                    continue
                theta[j], theta[c] = self.theta[j] + dj, self.theta[c] + dc
                score, _ = self._measure_moved(moved, points[d], static_off, theta, fixed[d])
                if score > best_score:
                    best_score, best = score, (dj, dc)
        if best is None:
            return False
        theta[j], theta[c] = self.theta[j] + best[0], self.theta[c] + best[1]
        self.set_state(theta, self.placement, best_score)
        return True


def _turn_each(points: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Points (..., 2) turned by each of ``angles``: shape (len(angles), ..., 2)."""
    shape = (len(angles),) + (1,) * (points.ndim - 1)
    c, s = np.cos(angles).reshape(shape), np.sin(angles).reshape(shape)
    out = np.empty((len(angles), *points.shape))
    out[..., 0] = c * points[..., 0] - s * points[..., 1]
    out[..., 1] = s * points[..., 0] + c * points[..., 1]
    return out


def _turn(points: np.ndarray, angle: float) -> np.ndarray:
    """Points (..., 2) turned counter-clockwise by ``angle`` about the origin."""
    c, s = np.cos(angle), np.sin(angle)
    out = np.empty_like(points)
    out[..., 0] = c * points[..., 0] - s * points[..., 1]
    out[..., 1] = s * points[..., 0] + c * points[..., 1]
    return out


def _limb_bones(template, bones: np.ndarray) -> np.ndarray:
    """Per drawn bone: True if it or a joint above it has a mirror partner."""
    limb = np.zeros(len(template.names), bool)
    for i, joint in enumerate(template.joints):
        parent = template.parents[i]
        limb[i] = joint.mirror is not None or (parent >= 0 and limb[parent])
    return limb[bones]

"""The fitting objective on a working canvas: IoU minus the plausibility penalties.

``Objective`` holds the current in-plane angles and canvas placement, renders candidate
poses incrementally (when one joint turns, the bones that do not move are drawn once
and reused) and counts every IoU evaluation against the budget. See ``fitting`` for
what the penalties are and why. The per-joint moves (``scan_joint`` and the like) are
``fit.scans.JointScans``, which ``Objective`` takes in.
"""

from __future__ import annotations

import cv2
import numpy as np

from herdstudio.core.errors import FitError
from herdstudio.core.pose.fit.scans import JointScans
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


class Objective(JointScans):
    """Scores poses of one chain on one canvas; keeps the current and the best state.

    Bones are drawn in two layers, the trunk (bones with no mirror partner above them:
    body, neck, head, tail) and the limbs (mirror-paired bones and what hangs from them),
    so that the overlap of limbs with the trunk can be measured at every evaluation.
    The per-joint moves come from ``JointScans`` (``fit.scans``).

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


def _limb_bones(template, bones: np.ndarray) -> np.ndarray:
    """Per drawn bone: True if it or a joint above it has a mirror partner."""
    limb = np.zeros(len(template.names), bool)
    for i, joint in enumerate(template.joints):
        parent = template.parents[i]
        limb[i] = joint.mirror is not None or (parent >= 0 and limb[parent])
    return limb[bones]

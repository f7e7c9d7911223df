"""The per-joint moves of the fitting objective: turn one joint, redraw only what it moves.

``JointScans`` gives ``Objective`` its incremental searches: a joint (``scan_joint``), a
joint's bones in the picture (``scan_global``), a joint and its child (``scan_pair``), or a
joint grown from the root with the bones below it hidden (``grow_joint``), each over a grid
of angle changes with the bones the joint does not move drawn once and reused; and the
per-joint coverage counts ``uncovered_without`` and ``limb_support``. They live apart
from the objective's state, drawing and scoring (``fit.objective``) because they are most
of its length and all work the same way.
"""

from __future__ import annotations

import cv2
import numpy as np

from herdstudio.core.pose.kinematics import Placement


class JointScans:
    """The per-joint moves of ``Objective`` (a mixin; ``Objective`` is the one user).

    It reads and sets the objective's state (``theta``, ``placement``, ``polys``,
    ``score``), bone tables (``moved``, ``static_bones``, ``is_limb``) and layers, and
    draws and scores through its methods (``_draw``, ``_fill``, ``_to_fixed``,
    ``_measure``, ``_consider_best``, ``model_polygons``, ``set_state``): see
    ``fit.objective.Objective`` for them.
    """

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

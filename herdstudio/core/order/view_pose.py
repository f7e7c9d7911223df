"""Which way each cut-out is seen and how it stands, from its silhouette against the herd's.

A motion cycle is one animal's motion seen from one side. A cut-out seen from the front
or from behind, one lying down, or only a piece of an animal does not belong to it, and
the optimizer would make it an extreme. Each mask is measured on a copy scaled to
``SIZE`` pixels (its long side), so the tests do not depend on the photo's resolution:

- *aspect*: width over height of its box;
- *symmetry*: the best overlap (IoU) of the silhouette with its own mirror image about a
  vertical axis (a frontal animal is near-symmetric, a profile is not);
- *leg gap*: the share of empty columns between the outer legs in the box's lowest quarter
  (legs as columns with ground showing between them);
- *leg ratio*: the share of the box's height below the body (rows under half as wide as
  the widest row), a calf's legs being long for its body.

Against the herd's medians, so it adapts to the species (``herd_reasons``):

- *seen from the front or from behind*: narrow (aspect under ``NARROW``) and symmetric
  (``SYMMETRIC``: legs, if any, as two columns either side of the middle), in a herd
  that is narrow too, or ``NARROWER`` than the median of a herd that shows its legs
  (median leg gap ``LEGS_SHOWN``: legless shapes, a breathing series of ellipses or birds
  in flight, narrow and widen as they move);
- *lying down*: ``LYING`` times flatter than the herd's median, with no leg gap in a herd
  that shows its legs;
- *only a piece*: cut by the photo's edge, and under ``EDGE_PIECE`` of the median area or,
  in a herd that shows its legs, with no leg gap (under ``NO_LEGS``) and ``NARROWER``
  than the herd: a head or a rump whose legs the frame cut off (COCO 312's head-only
  elephant; a whole galloper with its legs gathered, cut by the edge, is as long as the
  herd's bodies).

``calf_reasons`` flags a cut-out much smaller than a herd that shows its legs
(``CALF_AREA``) whose proportions differ (aspect or leg ratio); ``ordering`` leaves a
flagged one out only where it would break the cycle (its nearest shape distance
``CALF_BREAK`` times the herd's).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from herdstudio.core.order.left_out import medians_without_each, photo_size, touches_edge
from herdstudio.core.project.model import Project, mask_digest

SIZE = 64
NARROW = 0.9
NARROWER = 0.75
SYMMETRIC = 0.6
LYING = 1.5
LEGS_SHOWN = 0.25
NO_LEGS = 0.1  # a leg gap under this: no legs with ground between them
EDGE_PIECE = 0.35
CALF_AREA = 0.5
CALF_ASPECT = 1.2
CALF_LEGS = 0.15
CALF_BREAK = 1.6
KINDS = ("only a piece", "lying down", "seen from the front or from behind")
"""The view/pose reasons' openings, surest first."""


@dataclass(frozen=True, slots=True)
class Traits:
    """What a silhouette looks like: see the module docstring for each measure.

    Attributes
    ----------
    area : int
        Pixels of the mask as cut.
    aspect : float
        Width over height of its box.
    symmetry : float
        Best IoU with its own mirror image, 0..1.
    leg_gap : float
        Share of empty columns between the outer legs, 0..1.
    leg_ratio : float
        Share of the height below the body, 0..1.
    """

    area: int
    aspect: float
    symmetry: float
    leg_gap: float
    leg_ratio: float


def silhouette_traits(mask: np.ndarray) -> Traits:
    """The aspect, mirror symmetry, leg gap and leg ratio of one mask (area in pixels).

    Parameters
    ----------
    mask : (H, W) bool ndarray
        The cut-out's silhouette; measured on a copy whose long side is ``SIZE`` pixels.

    Returns
    -------
    Traits
        All zero but an aspect of 1 for an empty mask.
    """
    mask = np.asarray(mask, bool)
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        return Traits(0, 1.0, 0.0, 0.0, 0.0)
    crop = mask[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]
    h, w = crop.shape
    scale = SIZE / max(h, w)
    size = (max(1, round(w * scale)), max(1, round(h * scale)))
    small = cv2.resize(crop.astype(np.uint8), size, interpolation=cv2.INTER_AREA) > 0
    if not small.any():
        small = cv2.resize(crop.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST) > 0
    return Traits(
        int(np.count_nonzero(mask)), w / h, _symmetry(small), _leg_gap(small), _leg_ratio(small)
    )


_MEMO: dict[str, Traits] = {}
_MEMO_SIZE = 4096


def _traits(mask: np.ndarray) -> Traits:
    """``silhouette_traits`` remembered by mask digest: the pipeline's freshness checks ask
    for the same masks' traits on every refresh."""
    key = mask_digest(mask)
    if key not in _MEMO:
        if len(_MEMO) >= _MEMO_SIZE:
            _MEMO.clear()
        _MEMO[key] = silhouette_traits(mask)
    return _MEMO[key]


def _symmetry(mask: np.ndarray) -> float:
    """Best IoU of the mask with its mirror about a vertical axis in its middle 40%."""
    w = mask.shape[1]
    padded = np.pad(mask, ((0, 0), (w, w)))
    mirror = padded[:, ::-1]
    best = 0.0
    for twice_axis in range(round(2 * (w + 0.3 * w)), round(2 * (w + 0.7 * w)) + 1):
        shift = twice_axis - (padded.shape[1] - 1)
        flipped = np.roll(mirror, shift, axis=1)
        union = np.count_nonzero(padded | flipped)
        best = max(best, np.count_nonzero(padded & flipped) / max(union, 1))
    return float(best)


def _leg_gap(mask: np.ndarray) -> float:
    """Share of empty columns between the outer filled columns of the lowest quarter."""
    low = mask[int(mask.shape[0] * 0.75) :].any(axis=0)
    filled = np.flatnonzero(low)
    if filled.size < 2:
        return 0.0
    return float(1.0 - low[filled[0] : filled[-1] + 1].mean())


def _leg_ratio(mask: np.ndarray) -> float:
    """Share of the height below the lowest row at least half as wide as the widest."""
    widths = mask.sum(axis=1)
    body = np.flatnonzero(widths >= 0.5 * widths.max())
    return float((mask.shape[0] - 1 - body[-1]) / mask.shape[0])


@dataclass(frozen=True, slots=True)
class ViewPose:
    """One snapshot's view and pose, and why it does not belong to the cycle.

    Attributes
    ----------
    view : str
        ``"side"``, ``"front or rear"`` or ``"piece"``.
    pose : str
        ``"lying"`` where the silhouette tells, else ``""``.
    reason : str
        Why it is left out, in words; ``""`` when it belongs.
    """

    view: str
    pose: str
    reason: str


def herd_view_poses(
    masks: Sequence[np.ndarray], *, edge_cut: Sequence[bool] | None = None
) -> list[ViewPose]:
    """Each mask's view and pose against the herd's medians (the module docstring's rules).

    Parameters
    ----------
    masks : sequence of (H, W) bool ndarray
        The herd's silhouettes, one per snapshot.
    edge_cut : sequence of bool, optional
        Whether each mask reaches the photo's border (default: none does).

    Returns
    -------
    list of ViewPose
        One per mask; all side-on with no reason for fewer than three masks (too few to
        know what the herd looks like).
    """
    traits = [_traits(m) for m in masks]
    if len(traits) < 3:
        return [ViewPose("side", "", "")] * len(traits)
    cut = list(edge_cut) if edge_cut is not None else [False] * len(traits)
    herds = _herd_medians(traits)
    return [_view_pose(t, herds[i], cut[i]) for i, t in enumerate(traits)]


def herd_reasons(
    masks: Sequence[np.ndarray], *, edge_cut: Sequence[bool] | None = None
) -> list[str]:
    """For each mask, why its view or pose does not belong to a side-on cycle ("" if it does).

    Parameters
    ----------
    masks : sequence of (H, W) bool ndarray
        The herd's silhouettes.
    edge_cut : sequence of bool, optional
        Whether each mask reaches the photo's border.

    Returns
    -------
    list of str
        ``herd_view_poses``' reasons, in the order of ``masks``.
    """
    return [v.reason for v in herd_view_poses(masks, edge_cut=edge_cut)]


_NAMES = ("area", "aspect", "symmetry", "leg_gap", "leg_ratio")


def _herd_medians(traits: Sequence[Traits]) -> list[Traits]:
    """For each snapshot, the median traits of the herd without it."""
    table = np.array([[getattr(t, name) for name in _NAMES] for t in traits], float)
    columns = [medians_without_each(table[:, k]) for k in range(len(_NAMES))]
    return [Traits(*(float(c[i]) for c in columns)) for i in range(len(traits))]


def _view_pose(t: Traits, herd: Traits, cut: bool) -> ViewPose:
    """One snapshot's view, pose and reason, against the herd's median traits."""
    area = t.area / max(herd.area, 1.0)
    if cut and area < EDGE_PIECE:
        why = f"only a piece: {area:.0%} of the herd's median area, cut by the photo's edge"
        return ViewPose("piece", "", why)
    legs_shown = herd.leg_gap >= LEGS_SHOWN
    if cut and legs_shown and t.leg_gap < NO_LEGS and t.aspect < NARROWER * herd.aspect:
        why = (
            "only a piece: cut by the photo's edge, shorter than the herd's bodies and "
            "with none of the legs they show"
        )
        return ViewPose("piece", "", why)
    narrow_herd = herd.aspect < NARROW or legs_shown and t.aspect < NARROWER * herd.aspect
    if t.aspect < NARROW and t.symmetry >= SYMMETRIC and narrow_herd:
        why = (
            f"seen from the front or from behind: narrow (aspect {t.aspect:.2f}, herd "
            f"{herd.aspect:.2f}) and symmetric ({t.symmetry:.2f})"
        )
        return ViewPose("front or rear", "", why)
    if t.aspect > LYING * herd.aspect and t.leg_gap < NO_LEGS and legs_shown:
        why = (
            f"lying down: {t.aspect / herd.aspect:.1f}x flatter than the herd, "
            "no legs under the body"
        )
        return ViewPose("side", "lying", why)
    return ViewPose("side", "", "")


def reason_rank(reason: str) -> int:
    """Where a ``herd_reasons`` reason stands in ``KINDS`` (surest first).

    Parameters
    ----------
    reason : str
        A reason as ``herd_reasons`` words it.

    Returns
    -------
    int
        Its kind's index in ``KINDS``; ``len(KINDS)`` for any other text.
    """
    return next((i for i, kind in enumerate(KINDS) if reason.startswith(kind)), len(KINDS))


def calf_reasons(masks: Sequence[np.ndarray]) -> list[str]:
    """For each mask, a flag when it is much smaller than the herd with other proportions.

    Parameters
    ----------
    masks : sequence of (H, W) bool ndarray
        The silhouettes ordered together.

    Returns
    -------
    list of str
        "much smaller than the herd: a calf? (...)" with the numbers, or "" (always "" for
        fewer than three masks, or in a herd that does not show its legs).
    """
    traits = [_traits(m) for m in masks]
    if len(traits) < 3:
        return [""] * len(traits)
    out = []
    for t, herd in zip(traits, _herd_medians(traits), strict=True):
        area = t.area / max(herd.area, 1.0)
        aspect = t.aspect / herd.aspect
        legs = t.leg_ratio - herd.leg_ratio
        odd = abs(math.log(aspect)) > math.log(CALF_ASPECT) or abs(legs) > CALF_LEGS
        odd = odd and herd.leg_gap >= LEGS_SHOWN
        out.append(
            f"much smaller than the herd: a calf? (area {area:.0%} of the median, "
            f"aspect {aspect:.2f}x, legs {t.leg_ratio:.0%} of the height against "
            f"{herd.leg_ratio:.0%})"
            if area < CALF_AREA and odd
            else ""
        )
    return out


def view_poses(project: Project, view_id: str) -> dict[str, ViewPose]:
    """Each snapshot's (not excluded) view and pose against the rest of the view's herd.

    Parameters
    ----------
    project : Project
        Read only: the view's snapshots and its photo's size (for the edge test).
    view_id : str
        The view.

    Returns
    -------
    dict of str to ViewPose
        By snapshot id; empty unless ``View.axis`` is "side" (the rules know what a
        profile looks like, nothing else).
    """
    if project.views[view_id].axis != "side":
        return {}
    snapshots = project.snapshots_of(view_id, include_excluded=False)
    size = photo_size(project, view_id)
    found = herd_view_poses(
        [s.mask for s in snapshots], edge_cut=[touches_edge(s, size) for s in snapshots]
    )
    return {s.id: v for s, v in zip(snapshots, found, strict=True)}


def view_reasons(project: Project, view_id: str) -> dict[str, str]:
    """The view's snapshots (not excluded) whose view or pose does not belong, and why.

    Parameters
    ----------
    project : Project
        Read only.
    view_id : str
        The view.

    Returns
    -------
    dict of str to str
        Snapshot id to reason, only the snapshots with one (``view_poses``).
    """
    return {sid: v.reason for sid, v in view_poses(project, view_id).items() if v.reason}


def view_calves(project: Project, view_id: str, ids: Sequence[str]) -> dict[str, str]:
    """Of the snapshots ``ids`` (those ordered), the ones flagged as a calf, and why.

    Parameters
    ----------
    project : Project
        Read only: the snapshots' masks.
    view_id : str
        The view (kept for symmetry with ``view_reasons``).
    ids : sequence of str
        The snapshots ordered together.

    Returns
    -------
    dict of str to str
        Snapshot id to ``calf_reasons`` flag, only the flagged ones.
    """
    reasons = calf_reasons([project.snapshots[sid].mask for sid in ids])
    return {sid: r for sid, r in zip(ids, reasons, strict=True) if r}


def breaking_calves(
    matrix: np.ndarray, ids: Sequence[str], calves: Sequence[str]
) -> dict[str, float]:
    """The flagged ``calves`` whose nearest shape distance is ``CALF_BREAK`` times the herd's.

    Parameters
    ----------
    matrix : (n, n) float ndarray
        Shape distances between the snapshots ``ids``.
    ids : sequence of str
        The snapshot of each row of ``matrix``.
    calves : sequence of str
        The flagged ones (``view_calves``), a subset of ``ids``.

    Returns
    -------
    dict of str to float
        The calves that break the cycle, each with its nearest distance over the median
        nearest distance of the others.
    """
    matrix = np.asarray(matrix, float) + np.diag(np.full(len(ids), np.inf))
    nearest = matrix.min(axis=1)
    index = {sid: i for i, sid in enumerate(ids)}
    herds = medians_without_each(nearest) if len(ids) >= 2 else np.full(len(ids), np.nan)
    out = {}
    for sid in calves:
        i = index[sid]
        herd = float(herds[i])
        ratio = nearest[i] / herd if herd > 0 else math.inf
        if ratio > CALF_BREAK:
            out[sid] = float(ratio)
    return out

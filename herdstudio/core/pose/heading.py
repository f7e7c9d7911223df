"""Which way each animal faces: per-snapshot estimates, the herd's majority, auto-flip.

Three cues, all on the masks as cut from the photo (never the flipped ones):

1. *relative* (the strongest): every pair of silhouettes is compared as cut and with
   one mirrored (both scaled to one box); ``S[i, j] = sim(i, j) - sim(i, mirror j)`` is
   positive when the two face the same way. The signs of the leading eigenvector of S
   split the herd into two groups facing opposite ways;
2. *fit*: the template is fitted facing right and facing left with a small budget;
   the IoU difference says which way the snapshot faces (a fit alone often picks the
   wrong facing on a 50-pixel animal, the herd's sum rarely does);
3. *silhouette*: the head/tail asymmetry of the column-mass and top-outline profiles,
   compared with the same profiles of the template's rest pose drawn facing right.

The facings h (+1 right, -1 left) maximise ``sum_i own_i h_i + PAIR_WEIGHT *
sum_i<j S_ij h_i h_j``: each snapshot's own (fit + silhouette) evidence, plus a reward
for agreeing with the relative cue (exhaustively for up to 14 snapshots, else by
iterated conditional modes from each snapshot's own evidence). The relative cue alone misleads
on three-quarter views and partial heads (COCO 312), the own cue alone on 50-pixel
animals (COCO 597); ``PAIR_WEIGHT`` = 4 got both COCO 597 and 154 right (chosen on
597, 154, 312 and the synthetic herds: no held-out data). The herd's heading is the
majority. Each snapshot facing the other way is flipped; every fit of the view then
uses one facing (``view_flip``), so no fit faces backwards from its snapshot.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import cv2
import numpy as np

from herdstudio.core.errors import FitError
from herdstudio.core.pose import fitting
from herdstudio.core.pose.kinematics import ViewAxis, initial_placement
from herdstudio.core.pose.posing import view_template
from herdstudio.core.pose.render import render_skeleton
from herdstudio.core.pose.skeleton import Template, template_to_json
from herdstudio.core.project.model import (
    Heading,
    Progress,
    Project,
    Snapshot,
    fingerprint,
    mask_digest,
)

BOX = (48, 32)  # (width, height) every silhouette is scaled to for the relative cue
QUICK_BUDGET = 600  # IoU evaluations per facing for the fit cue
FIT_UNIT = 0.02  # an IoU difference of this much counts as one unit of evidence
PAIR_WEIGHT = 4.0  # evidence units per unit of relative agreement S_ij
EXHAUSTIVE = 14  # up to this many snapshots the best facings are found exhaustively


@dataclass(frozen=True, slots=True)
class Estimate:
    """One snapshot's heading evidence, positive = facing right in the photo."""

    relative_group: int  # +1 / -1: which of the herd's two mirror groups it belongs to
    relative_strength: float  # how clearly it belongs there (mean S agreement)
    fit_vote: float  # IoU(facing right) - IoU(facing left) of the quick fits
    silhouette_vote: float  # profile agreement with the template facing right minus left

    @property
    def own(self) -> float:
        """The snapshot's own evidence (fit + silhouette), in units, positive = right."""
        return float(
            np.clip(self.fit_vote / FIT_UNIT, -3, 3) + np.clip(self.silhouette_vote, -1, 1)
        )


def estimate_headings(
    masks: Sequence[np.ndarray],
    template: Template,
    axis: ViewAxis = "side",
    *,
    rng: int = 0,
    progress: Progress | None = None,
) -> tuple[str, list[str], list[float], list[Estimate]]:
    """(herd facing, facing of each mask, confidence of each, the evidence) for masks
    as cut from one photo; facings are ``"left"`` or ``"right"``."""
    if not masks:
        raise FitError("no silhouettes to estimate a heading from")
    groups, strengths, pairs = relative_groups(masks)
    reference = _template_profiles(template, axis)
    estimates = []
    for i, mask in enumerate(masks):
        estimates.append(
            Estimate(
                int(groups[i]),
                float(strengths[i]),
                fit_vote(template, mask, axis, rng=rng),
                silhouette_vote(mask, reference),
            )
        )
        if progress is not None:
            progress(i + 1, len(masks))
    own = np.array([e.own for e in estimates])
    facing = best_facings(own, pairs)
    # a snapshot's score: its own evidence plus what agreeing with the others adds
    scores = facing * np.abs(own + PAIR_WEIGHT * (pairs @ facing))
    scores = [float(v) if v != 0 else float(facing[i]) * 1e-3 for i, v in enumerate(scores)]
    facings = ["right" if s >= 0 else "left" for s in scores]
    right = facings.count("right")
    if right * 2 == len(facings):
        herd_facing = "right" if sum(scores) >= 0 else "left"
    else:
        herd_facing = "right" if right * 2 > len(facings) else "left"
    confidence = [float(np.tanh(abs(s) / 2.0)) for s in scores]
    return herd_facing, facings, confidence, estimates


def relative_groups(masks: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mirror group (+1/-1) of each mask, how clearly it belongs there, and S.

    ``S[i, j]`` = soft IoU of i with j minus with j mirrored, both scaled to one box;
    the groups are the signs of the leading eigenvector of S (the first mask in +1).
    """
    boxes = [_boxed(m) for m in masks]
    n = len(boxes)
    s = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1, n):
            same = _soft_iou(boxes[i], boxes[j])
            mirrored = _soft_iou(boxes[i], boxes[j][:, ::-1])
            s[i, j] = s[j, i] = same - mirrored
    if n < 2 or not np.any(s):
        return np.ones(n, int), np.zeros(n), s
    values, vectors = np.linalg.eigh(s)
    v = vectors[:, int(np.argmax(values))]
    groups = np.where(v >= 0, 1, -1)
    if groups[0] < 0:
        groups = -groups
    strength = (s @ groups) * groups / max(n - 1, 1)
    return groups, strength, s


def best_facings(own: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """Facings (+1/-1) maximising ``own @ h + PAIR_WEIGHT * sum_i<j pairs_ij h_i h_j``."""
    n = len(own)
    w = PAIR_WEIGHT * np.asarray(pairs, float)

    if n <= EXHAUSTIVE:
        codes = np.arange(2**n)[:, None] >> np.arange(n)[None, :] & 1
        candidates = 2 * codes - 1
        energies = candidates @ own + 0.5 * np.einsum("ki,ij,kj->k", candidates, w, candidates)
        return candidates[int(np.argmax(energies))].astype(float)
    h = np.where(own >= 0, 1.0, -1.0)
    for _ in range(4 * n):  # iterated conditional modes from each one's own evidence
        field = own + w @ h
        flip = np.nonzero(np.sign(field) * h < 0)[0]
        if flip.size == 0:
            break
        h[flip[0]] = -h[flip[0]]
    return h


def fit_vote(template: Template, mask: np.ndarray, axis: ViewAxis, *, rng: int = 0) -> float:
    """IoU of a quick fit facing right minus one facing left (positive: faces right)."""
    right, left = (
        fitting.fit_pose(template, mask, axis=axis, flip=flip, budget=QUICK_BUDGET, rng=rng).iou
        for flip in (False, True)
    )
    return float(right - left)


def silhouette_vote(mask: np.ndarray, reference: np.ndarray) -> float:
    """Correlation of the mask's head/tail profiles with the template facing right,
    minus with it facing left (the template's profiles mirrored)."""
    profile = _profiles(np.asarray(mask, bool))
    mirrored = _profiles(np.asarray(mask, bool)[:, ::-1])
    return float(_corr(profile, reference) - _corr(mirrored, reference))


def _template_profiles(template: Template, axis: ViewAxis) -> np.ndarray:
    """The profiles of the template's rest pose drawn facing right."""
    unit = np.zeros((64, 128), bool)
    unit[8:56, 8:120] = True
    placement = initial_placement(unit, template, axis, flip=False)
    drawn = render_skeleton(template, None, axis, placement, unit.shape)
    return _profiles(drawn) if drawn.any() else np.zeros(64)


def _profiles(mask: np.ndarray) -> np.ndarray:
    """Column mass and top outline over 32 columns of the tight box, each standardised."""
    box = _tight(mask).astype(np.float32)
    h, w = box.shape
    scaled = cv2.resize(box, (32, max(8, round(32 * h / max(w, 1)))), interpolation=cv2.INTER_AREA)
    mass = scaled.sum(axis=0)
    filled = scaled > 0.5
    top = np.where(filled.any(axis=0), np.argmax(filled, axis=0), scaled.shape[0]).astype(float)
    height = scaled.shape[0] - top
    return np.concatenate([_standard(mass), _standard(height)])


def _standard(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, float)
    spread = v.std()
    return (v - v.mean()) / spread if spread > 1e-9 else np.zeros_like(v)


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.dot(a, b) / len(a)) if len(a) else 0.0


def _tight(mask: np.ndarray) -> np.ndarray:
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        raise FitError("an empty silhouette has no heading")
    return mask[rows.min() : rows.max() + 1, cols.min() : cols.max() + 1]


def _boxed(mask: np.ndarray) -> np.ndarray:
    """The tight mask scaled to ``BOX`` and blurred a little (soft, for a robust IoU)."""
    box = cv2.resize(
        _tight(np.asarray(mask, bool)).astype(np.float32), BOX, interpolation=cv2.INTER_AREA
    )
    return cv2.GaussianBlur(box, (5, 5), 1.0)


def _soft_iou(a: np.ndarray, b: np.ndarray) -> float:
    union = np.maximum(a, b).sum()
    return float(np.minimum(a, b).sum() / union) if union > 0 else 0.0


# --- project level ---------------------------------------------------------------------------


def heading_inputs(project: Project, view_id: str) -> str:
    """Fingerprint of what a view's heading estimate depends on: masks, template, axis."""
    view = project.views[view_id]
    axis = view.axis if isinstance(view.axis, str) else [float(c) for c in view.axis]
    masks = [[s.id, mask_digest(s.mask)] for s in project.snapshots_of(view_id)]
    template = template_to_json(view_template(project, view_id))
    return fingerprint("heading", masks, axis, template, project.parameters.seed, QUICK_BUDGET)


def compute_heading(project: Project, view_id: str, *, progress: Progress | None = None) -> Heading:
    """The heading estimate of every snapshot of a view (excluded ones too) and the herd's."""
    snapshots = project.snapshots_of(view_id)
    view = project.views[view_id]
    herd, facings, confidence, _ = estimate_headings(
        [s.mask for s in snapshots],
        view_template(project, view_id),
        view.axis,
        rng=project.parameters.seed,
        progress=progress,
    )
    return Heading(
        view=view_id,
        facing=herd,
        snapshots={s.id: f for s, f in zip(snapshots, facings, strict=True)},
        confidence={s.id: round(c, 4) for s, c in zip(snapshots, confidence, strict=True)},
        digests={s.id: mask_digest(s.mask) for s in snapshots},
        inputs=heading_inputs(project, view_id),
    )


def heading_flips(
    project: Project, heading: Heading, previous: Heading | None = None
) -> dict[str, Snapshot]:
    """The snapshots whose ``flipped`` flag the estimate changes, as new values.

    A snapshot whose mask and estimate are the same as in ``previous`` keeps its flag
    (the user may have overridden it with H); new or changed ones follow the estimate.
    """
    out = {}
    for sid, facing in heading.snapshots.items():
        snapshot = project.snapshots.get(sid)
        if snapshot is None:
            continue
        if (
            previous is not None
            and previous.digests.get(sid) == heading.digests.get(sid)
            and previous.snapshots.get(sid) == facing
            and previous.facing == heading.facing
        ):
            continue
        flipped = facing != heading.facing
        if snapshot.flipped != flipped:
            out[sid] = replace(snapshot, flipped=flipped)
    return out


def apply_heading(project: Project, heading: Heading, previous: Heading | None = None) -> list[str]:
    """Flip the snapshots facing away from the herd (``heading_flips``) and store the
    estimate; returns the ids whose flag changed."""
    flips = heading_flips(project, heading, previous)
    project.snapshots.update(flips)
    project.headings[heading.view] = heading
    return list(flips)


def snapshot_heading(project: Project, snapshot_id: str) -> str:
    """How a snapshot reads for the user: ``"right"``/``"left"`` (estimated, in the photo),
    with ``" (flipped)"`` when it is mirrored to face the herd; ``""`` if not estimated."""
    snapshot = project.snapshots[snapshot_id]
    heading = project.headings.get(snapshot.view)
    if heading is None or snapshot_id not in heading.snapshots:
        return ""
    return heading.snapshots[snapshot_id] + (" (flipped)" if snapshot.flipped else "")

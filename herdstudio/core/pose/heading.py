"""Which way each animal faces: per-snapshot estimates, the herd's majority, auto-flip.

Each snapshot's *own* evidence is a weighted sum of three votes on its mask as cut
(``facing_cues``: the quick template fits both ways, the head/tail profiles, and where
the upper body sits over the legs). The *relative* cue compares every pair of
silhouettes as cut and with one mirrored (both scaled to one box):
``S[i, j] = sim(i, j) - sim(i, mirror j)`` is positive when the two face the same way.
The facings h (+1 right, -1 left) maximise ``sum_i own_i h_i + PAIR_WEIGHT *
sum_i<j S_ij h_i h_j`` (exhaustively for up to 14 snapshots, else by iterated conditional
modes from each snapshot's own evidence).

A snapshot is "cannot tell" (``UNKNOWN``) when its silhouette is tall and nearly its own
mirror image (seen from the front or behind); it follows the herd's facing for fitting.
(Calling weak, split evidence "cannot tell" too was tried: it turned more right guesses
than wrong ones into "cannot tell" on COCO and Weizmann; such a guess keeps its low
confidence instead, and the GUI asks to check it.) Its confidence is low whenever its
cues disagree (at most ``SPLIT_CAP``), one of them is weak (at most ``WEAK_CAP``) or the
animal is under ``SMALL`` pixels long (at most ``SMALL_CAP``); only
three clear, agreeing cues may exceed that (on the tuning photos and 80 Weizmann horses,
animals with all cues agreeing were right 98.5% of the time, with a split 53-71%). The
herd's heading is the confidence-weighted majority, and its confidence is the mean signed
agreement with it: near 0 when the snapshots disagree or are unsure. No confidence
exceeds the herd's ``consistency``: when the snapshots' own cues contradict what the
pairwise comparison says (they face one way, their cues split), the cues do not read
this kind of animal, whichever way they vote. Each snapshot facing
the other way is flipped, so every fit of the view uses one facing (``view_flip``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from herdstudio.core.errors import FitError
from herdstudio.core.pose import facing_cues as cues
from herdstudio.core.pose import fitting
from herdstudio.core.pose.facing_cues import UNKNOWN
from herdstudio.core.pose.facing_text import facing_text
from herdstudio.core.pose.kinematics import ViewAxis
from herdstudio.core.pose.posing import view_template
from herdstudio.core.pose.skeleton import Template, template_to_json
from herdstudio.core.progress import span
from herdstudio.core.project.model import (
    Heading,
    Progress,
    Project,
    Snapshot,
    fingerprint,
    mask_digest,
)

PAIR_WEIGHT = 2.0  # evidence units per unit of relative agreement S_ij
EXHAUSTIVE = 14  # up to this many snapshots the best facings are found exhaustively
CONFIDENCE_UNIT = 3.0  # a margin of this many evidence units gives confidence tanh(1)
STRONG = 0.25  # a vote at least this clear counts as a strong cue
WEAK_CAP = 0.85  # the most confidence when the cues agree but one is weak
SPLIT_CAP = 0.6  # the most confidence when the cues disagree
SMALL = 40  # a silhouette shorter than this (pixels) has a head of a few pixels only...
SMALL_CAP = 0.6  # ...and at most this confidence (COCO 520's 20-36 px gulls)


@dataclass(frozen=True, slots=True)
class Estimate:
    """One snapshot's heading evidence, positive = facing right in the photo."""

    relative_group: int  # +1 / -1: which of the herd's two mirror groups it belongs to
    relative_strength: float  # how clearly it belongs there (mean S agreement)
    fit_vote: float  # IoU(facing right) - IoU(facing left) of the quick fits
    silhouette_vote: float  # profile agreement with the template facing right minus left
    body_lead: float = 0.0  # upper body's centroid right of the legs', share of the width
    symmetry: float = 0.0  # soft IoU with its own mirror image
    aspect: float = 1.0  # width / height of the silhouette
    length: int = 1000  # the silhouette's longer side, in pixels

    @property
    def votes(self) -> np.ndarray:
        """The cues as votes in -1..1 (``facing_cues.CUES`` order)."""
        return cues.votes(self.fit_vote, self.silhouette_vote, self.body_lead)

    @property
    def frontal(self) -> bool:
        """Seen from the front or behind: no facing to tell."""
        return cues.cannot_tell(self.symmetry, self.aspect)

    @property
    def own(self) -> float:
        """The snapshot's own evidence in units, positive = right (0 when frontal)."""
        return 0.0 if self.frontal else float(cues.WEIGHTS @ self.votes)


@dataclass(frozen=True, slots=True)
class Facings:
    """The result of ``estimate_headings``: the herd's facing and each snapshot's."""

    herd: str  # "left" or "right"
    herd_confidence: float  # 0..1, low when the snapshots disagree or are unsure
    facings: list[str]  # "left", "right" or UNKNOWN, one per mask
    confidence: list[float]  # 0..1, one per mask
    estimates: list[Estimate]


def estimate_headings(
    masks: Sequence[np.ndarray],
    template: Template,
    axis: ViewAxis = "side",
    *,
    rng: int = 0,
    progress: Progress | None = None,
) -> Facings:
    """The facing of each mask as cut from one photo and of the herd, with confidences.

    ``progress`` is called after every snapshot of each part (the pairwise comparison,
    then the cues) and during each quick fit; it may raise ``Cancelled``.
    """
    if not masks:
        raise FitError("no silhouettes to estimate a heading from")
    n = len(masks)
    groups, strengths, pairs = relative_groups(masks, progress=span(progress, 0, n, 3 * n))
    reference = cues.template_profiles(template, axis)
    estimates = []
    for i, mask in enumerate(masks):
        part = span(progress, n + 2 * i, n + 2 * i + 2, 3 * n)
        estimates.append(_estimate(mask, template, axis, reference, rng, part))
        estimates[-1] = replace(estimates[-1], relative_group=int(groups[i]))
        estimates[-1] = replace(estimates[-1], relative_strength=float(strengths[i]))
    return combine(estimates, pairs)


def _estimate(
    mask: np.ndarray,
    template: Template,
    axis: ViewAxis,
    reference: np.ndarray,
    rng: int,
    progress: Progress | None,
) -> Estimate:
    """One snapshot's cues (its relative group is filled in by the caller)."""
    symmetry, aspect = cues.mirror_symmetry(mask)
    right, left = (
        fitting.fit_pose(
            template,
            mask,
            axis=axis,
            flip=flip,
            budget=cues.QUICK_BUDGET,
            rng=rng,
            progress=span(progress, k, k + 1, 2),
        ).iou
        for k, flip in enumerate((False, True))
    )
    if progress is not None:
        progress(1, 1)
    silhouette = cues.silhouette_vote(mask, reference)
    length = max(np.ptp(np.nonzero(mask), axis=1)) + 1
    lead = cues.body_lead(mask)
    return Estimate(1, 0.0, float(right - left), silhouette, lead, symmetry, aspect, int(length))


def combine(estimates: Sequence[Estimate], pairs: np.ndarray) -> Facings:
    """Facings, confidences and the herd's facing from the evidence and the pairs."""
    own = np.array([e.own for e in estimates])
    frontal = np.array([e.frontal for e in estimates])
    pairs = np.where(frontal[:, None] | frontal[None, :], 0.0, np.asarray(pairs, float))
    h = best_facings(own, pairs)
    margin = h * (own + PAIR_WEIGHT * (pairs @ h))
    herd_cap = consistency(own, np.array([e.relative_group for e in estimates]))
    facings, confidence = [], []
    for i, e in enumerate(estimates):
        agreeing = e.votes * h[i]
        value = min(float(np.tanh(max(margin[i], 0.0) / CONFIDENCE_UNIT)), herd_cap)
        split = bool(np.any(agreeing <= 0))
        value = min(value, SPLIT_CAP if split else WEAK_CAP if np.any(agreeing < STRONG) else 1)
        value = min(value, SMALL_CAP) if e.length < SMALL else value
        facings.append(UNKNOWN if e.frontal else "right" if h[i] > 0 else "left")
        confidence.append(0.0 if e.frontal else round(value, 4))
    herd, herd_confidence = herd_facing(facings, confidence, float(margin @ h))
    return Facings(herd, herd_confidence, facings, confidence, list(estimates))


def consistency(own: np.ndarray, groups: np.ndarray) -> float:
    """How far the snapshots' own evidence agrees with their mirror groups, 0..1.

    Parameters
    ----------
    own : (n,) float ndarray
        Each snapshot's own evidence, positive = right (0 for "cannot tell").
    groups : (n,) int ndarray
        Each snapshot's mirror group (+1/-1) from the pairwise comparison.

    Returns
    -------
    float
        ``|own @ groups| / sum |own|``: 1 when every snapshot's cues point the way its
        group does, near 0 when they cancel out (the cues do not read this species:
        DAVIS's bear against the horse-like quadruped template, 0.3-0.45, where every
        herd of the tuning photos and Weizmann horses is at 0.74 or more); 1 without
        any own evidence. Every confidence of the herd is capped at this value.
    """
    total = float(np.abs(own).sum())
    return 1.0 if total <= 0 else float(abs(own @ groups)) / total


def herd_facing(
    facings: Sequence[str], confidence: Sequence[float], tie: float = 0.0
) -> tuple[str, float]:
    """The confidence-weighted majority of the snapshots that can be told, and how far
    they agree on it: ``|sum of signed confidences| / number of snapshots``."""
    pairs = zip(facings, confidence, strict=True)
    signed = [c if f == "right" else -c for f, c in pairs if f != UNKNOWN]
    total = sum(signed)
    if total == 0:
        told = [f for f in facings if f != UNKNOWN]
        total = told.count("right") - told.count("left") or tie
    herd = "left" if total < 0 else "right"
    agreement = abs(sum(signed)) / max(len(facings), 1)
    return herd, round(float(min(agreement, 1.0)), 4)


def relative_groups(
    masks: Sequence[np.ndarray], *, progress: Progress | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mirror group (+1/-1) of each mask, how clearly it belongs there, and S.

    ``S[i, j]`` = soft IoU of i with j minus with j mirrored, both scaled to one box;
    the groups are the signs of the leading eigenvector of S (the first mask in +1).
    One row of S per step, ``progress`` after each.
    """
    boxes = [cues.boxed(m) for m in masks]
    n = len(boxes)
    flat = np.stack([b.ravel() for b in boxes]) if n else np.zeros((0, 1))
    mirrored = np.stack([b[:, ::-1].ravel() for b in boxes]) if n else flat
    s = np.zeros((n, n))
    for i in range(n):
        s[i] = _soft_ious(flat[i], flat) - _soft_ious(flat[i], mirrored)
        if progress is not None:
            progress(i + 1, n)
    np.fill_diagonal(s, 0.0)
    s = (s + s.T) / 2
    if n < 2 or not np.any(s):
        return np.ones(n, int), np.zeros(n), s
    values, vectors = np.linalg.eigh(s)
    v = vectors[:, int(np.argmax(values))]
    groups = np.where(v >= 0, 1, -1)
    if groups[0] < 0:
        groups = -groups
    strength = (s @ groups) * groups / max(n - 1, 1)
    return groups, strength, s


def _soft_ious(a: np.ndarray, many: np.ndarray) -> np.ndarray:
    """Soft IoU of the flat box ``a`` with each row of ``many``."""
    union = np.maximum(a, many).sum(axis=1)
    inter = np.minimum(a, many).sum(axis=1)
    return np.divide(inter, union, out=np.zeros_like(union), where=union > 0)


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


# --- project level ---------------------------------------------------------------------------


def heading_inputs(project: Project, view_id: str) -> str:
    """Fingerprint of what a view's heading estimate depends on: masks, template, axis."""
    view = project.views[view_id]
    axis = view.axis if isinstance(view.axis, str) else [float(c) for c in view.axis]
    masks = [[s.id, mask_digest(s.mask)] for s in project.snapshots_of(view_id)]
    template = template_to_json(view_template(project, view_id))
    # unchanged by issue 19's cues: a saved estimate stays fresh (facings mean the same)
    return fingerprint("heading", masks, axis, template, project.parameters.seed, cues.QUICK_BUDGET)


def compute_heading(project: Project, view_id: str, *, progress: Progress | None = None) -> Heading:
    """The heading estimate of every snapshot of a view (excluded ones too) and the herd's.

    A facing the user set (``Heading.manual``) is kept while its mask is unchanged.
    """
    snapshots = project.snapshots_of(view_id)
    view = project.views[view_id]
    found = estimate_headings(
        [s.mask for s in snapshots],
        view_template(project, view_id),
        view.axis,
        rng=project.parameters.seed,
        progress=progress,
    )
    facings = {s.id: f for s, f in zip(snapshots, found.facings, strict=True)}
    confidence = {s.id: c for s, c in zip(snapshots, found.confidence, strict=True)}
    digests = {s.id: mask_digest(s.mask) for s in snapshots}
    previous = project.headings.get(view_id)
    manual = tuple(
        sid
        for sid in (previous.manual if previous is not None else ())
        if sid in digests and previous.digests.get(sid) == digests[sid]
    )
    for sid in manual:
        facings[sid], confidence[sid] = previous.snapshots[sid], 1.0
    herd, herd_confidence = found.herd, found.herd_confidence
    if manual:  # the user's facings count, but never turn the herd round (no mass flips)
        majority, agreement = herd_facing(list(facings.values()), list(confidence.values()))
        herd_confidence = agreement if majority == herd else 0.0
    return Heading(
        view=view_id,
        facing=herd,
        snapshots=facings,
        confidence=confidence,
        digests=digests,
        inputs=heading_inputs(project, view_id),
        herd_confidence=herd_confidence,
        manual=manual,
    )


def wants_flip(heading: Heading, snapshot_id: str) -> bool:
    """Whether a snapshot must be mirrored to face the herd (never for "cannot tell")."""
    facing = heading.snapshots.get(snapshot_id, UNKNOWN)
    return facing != UNKNOWN and facing != heading.facing


def heading_flips(
    project: Project, heading: Heading, previous: Heading | None = None
) -> dict[str, Snapshot]:
    """The snapshots whose ``flipped`` flag the estimate changes, as new values.

    A snapshot whose mask and estimate are the same as in ``previous`` keeps its flag
    (the user may have overridden it); new or changed ones follow the estimate.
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
        flipped = wants_flip(heading, sid)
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


def set_facing(project: Project, snapshot_id: str, facing: str) -> tuple[Heading, Snapshot]:
    """The view's heading with the user's facing of one snapshot (kept on refreshes,
    confidence 1) and the snapshot flipped, or not, to face the herd."""
    snapshot = project.snapshots[snapshot_id]
    old = project.headings.get(snapshot.view)
    if old is None:
        raise FitError(f"view {snapshot.view!r} has no heading estimate yet: order it first")
    facings = {**old.snapshots, snapshot_id: facing}
    confidence = {**old.confidence, snapshot_id: 1.0}
    manual = tuple(sorted({*old.manual, snapshot_id}))
    new = replace(old, snapshots=facings, confidence=confidence, manual=manual)
    return new, replace(snapshot, flipped=wants_flip(new, snapshot_id))


def snapshot_heading(project: Project, snapshot_id: str) -> str:
    """How a snapshot reads for the user: ``"right"``/``"left"``/``"cannot tell"``
    (estimated, in the photo), with ``" (flipped)"`` when it is mirrored to face the herd
    and ``", set by hand"`` for the user's; ``""`` if not estimated."""
    text = facing_text(project, snapshot_id)
    if not text:
        return ""
    heading = project.headings[project.snapshots[snapshot_id].view]
    manual = ", set by hand" if snapshot_id in heading.manual else ""
    return text + (" (flipped)" if project.snapshots[snapshot_id].flipped else "") + manual

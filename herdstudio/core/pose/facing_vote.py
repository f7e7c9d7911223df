"""Which way each animal faces, from the evidence: the herd's facings and confidences.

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
animals with all cues agreeing were right 98.5% of the time, with a split 53-71%). No
confidence exceeds the herd's ``consistency``: when the snapshots' own cues contradict
what the pairwise comparison says (they face one way, their cues split), the cues do not
read this kind of animal, whichever way they vote. The herd's heading is the
confidence-weighted majority, and its confidence is the mean signed agreement with it:
near 0 when the snapshots disagree or are unsure. ``heading`` runs this on a view.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from herdstudio.core.pose import facing_cues as cues
from herdstudio.core.pose.facing_cues import UNKNOWN
from herdstudio.core.project.model import Progress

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
    """One snapshot's heading evidence, positive = facing right in the photo.

    Attributes
    ----------
    relative_group : int
        +1 / -1: which of the herd's two mirror groups it belongs to.
    relative_strength : float
        How clearly it belongs there (mean S agreement).
    fit_vote : float
        IoU facing right minus IoU facing left of the quick fits.
    silhouette_vote : float
        Profile agreement with the template facing right minus facing left.
    body_lead : float
        The upper body's centroid right of the legs', as a share of the width.
    symmetry : float
        Soft IoU with its own mirror image.
    aspect : float
        Width over height of the silhouette.
    length : int
        The silhouette's longer side, in pixels.
    """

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
    """The result of ``estimate_headings``: the herd's facing and each snapshot's.

    Attributes
    ----------
    herd : str
        "left" or "right".
    herd_confidence : float
        0..1, low when the snapshots disagree or are unsure.
    facings : list of str
        "left", "right" or ``UNKNOWN``, one per mask.
    confidence : list of float
        0..1, one per mask.
    estimates : list of Estimate
        The evidence behind them.
    """

    herd: str  # "left" or "right"
    herd_confidence: float  # 0..1, low when the snapshots disagree or are unsure
    facings: list[str]  # "left", "right" or UNKNOWN, one per mask
    confidence: list[float]  # 0..1, one per mask
    estimates: list[Estimate]


def combine(estimates: Sequence[Estimate], pairs: np.ndarray) -> Facings:
    """Facings, confidences and the herd's facing from the evidence and the pairs.

    Parameters
    ----------
    estimates : sequence of Estimate
        Each snapshot's evidence, its relative group filled in.
    pairs : (n, n) float ndarray
        The relative cue S (``relative_groups``).

    Returns
    -------
    Facings
        Confidences capped as the module docstring says.
    """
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
    they agree on it.

    Parameters
    ----------
    facings : sequence of str
        "left", "right" or ``UNKNOWN`` per snapshot.
    confidence : sequence of float
        0..1 per snapshot.
    tie : float
        Decides a tie of counts too (positive: right).

    Returns
    -------
    tuple of (str, float)
        "left" or "right", and ``|sum of signed confidences| / number of snapshots``.
    """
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

    Parameters
    ----------
    masks : sequence of (H, W) bool ndarray
        The silhouettes as cut.
    progress : Progress, optional
        Called after each row of S; may raise ``Cancelled``.

    Returns
    -------
    groups : (n,) int ndarray
        The signs of the leading eigenvector of S (the first mask in +1).
    strength : (n,) float ndarray
        Mean agreement of each mask with its group.
    pairs : (n, n) float ndarray
        ``S[i, j]`` = soft IoU of i with j minus with j mirrored, both scaled to one box.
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
    """Facings (+1/-1) maximising ``own @ h + PAIR_WEIGHT * sum_i<j pairs_ij h_i h_j``.

    Parameters
    ----------
    own : (n,) float ndarray
        Each snapshot's own evidence.
    pairs : (n, n) float ndarray
        The relative cue S.

    Returns
    -------
    (n,) float ndarray
        +1 / -1 per snapshot: exhaustive up to ``EXHAUSTIVE`` snapshots, else iterated
        conditional modes from each one's own evidence.
    """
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

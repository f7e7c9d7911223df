"""The herd's shape prior: accepted silhouettes scaled into a new rectangle, weighted.

``shape_prior`` scales every accepted cut-out's silhouette (and its mirror image, since
animals face either way) into the new rectangle, keeps per member the orientation that
correlates better with the colour evidence there, and averages them weighted by
exp(correlation / ``AGREEMENT_TEMPERATURE``): silhouettes that agree with what the
rectangle shows count most. ``prior_labels`` turns prior and colour into GrabCut start
labels. Used by ``herd.herd_cut`` when a plain colour cut fails on a herd.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from herdstudio.core.cut.cleanup import crop_to_mask
from herdstudio.core.errors import MaskError

Box = tuple[int, int, int, int]

PRIOR_WEIGHT = 1.0
"""Weight of the shape prior's log-odds against the colour log-likelihood ratio."""
COLOUR_WEIGHT = 0.5
PRIOR_CLIP = 0.05
"""The prior is clipped to [PRIOR_CLIP, 1 - PRIOR_CLIP] before taking log-odds."""
SURE_FG_PRIOR = 0.85
"""Where the prior is at least this (eroded, colour agreeing), start as sure foreground."""
CORE_EROSION = 0.1
"""Erosion of that core, as a share of the box's shorter side."""
AGREEMENT_TEMPERATURE = 0.1
"""Softness of the member weights exp(correlation / T)."""


@dataclass(frozen=True, eq=False)
class Member:
    """An accepted cut-out of the same view.

    Attributes
    ----------
    mask : (h, w) bool ndarray
        Covering ``bbox``.
    bbox : (x, y, w, h) tuple of int
        Photo pixels.
    """

    mask: np.ndarray
    bbox: Box


def _silhouettes(members: Sequence[Member], size: tuple[int, int]) -> list[np.ndarray]:
    """Each member's mask scaled into a (w, h) box (float32 in [0, 1]), then its mirror."""
    out = []
    for member in members:
        mask, _ = crop_to_mask(member.mask)
        scaled = cv2.resize(mask.astype(np.float32), size, interpolation=cv2.INTER_AREA)
        out += [scaled, scaled[:, ::-1].copy()]
    return out


def _correlation(silhouette: np.ndarray, evidence: np.ndarray) -> float:
    a = silhouette - silhouette.mean()
    b = evidence - evidence.mean()
    denominator = math.sqrt(float((a * a).sum() * (b * b).sum()))
    return float((a * b).sum() / denominator) if denominator > 0 else 0.0


def herd_shape_prior(
    members: Sequence[Member], size: tuple[int, int], evidence: np.ndarray
) -> np.ndarray:
    """The members' weighted mean silhouette in a (w, h) box.

    Each member (its tight silhouette scaled to the box) keeps the orientation, as it is or
    mirrored, that correlates better with ``evidence``, and is weighted by
    exp(correlation / ``AGREEMENT_TEMPERATURE``).

    Parameters
    ----------
    members : sequence of Member
    size : (w, h) tuple of int
    evidence : (h, w) float ndarray
        The colour log-likelihood ratio (animal vs background) in the box.

    Returns
    -------
    (h, w) float32 ndarray
        In [0, 1].

    Raises
    ------
    MaskError
        No members.
    """
    shapes = _silhouettes(members, size)
    if not shapes:
        raise MaskError("a shape prior needs at least one accepted cut-out")
    scores = [_correlation(s, evidence) for s in shapes]
    best = [i if scores[i] >= scores[i + 1] else i + 1 for i in range(0, len(shapes), 2)]
    weights = np.exp((np.array([scores[i] for i in best]) - max(scores)) / AGREEMENT_TEMPERATURE)
    stack = np.array([shapes[i] for i in best])
    return np.tensordot(weights / weights.sum(), stack, axes=1).astype(np.float32)


def prior_labels(labels: np.ndarray, box: Box, prior: np.ndarray, evidence) -> np.ndarray:
    """``labels`` with the inside of ``box`` set from the shape prior and the colour evidence.

    Probable foreground where their weighted log-odds sum is positive, sure foreground on
    the prior's eroded core where the colour agrees; sure background (accepted animals) is
    kept.

    Parameters
    ----------
    labels : (H, W) uint8 ndarray
        A GrabCut label map; not modified.
    box : (x0, y0, x1, y1) tuple of int
        In ``labels``'s pixels.
    prior : (y1 - y0, x1 - x0) float ndarray
        From ``shape_prior``, in [0, 1].
    evidence : (y1 - y0, x1 - x0) float ndarray
        As for ``shape_prior``; clipped to [-10, 10].

    Returns
    -------
    (H, W) uint8 ndarray
    """
    x0, y0, x1, y1 = box
    p = np.clip(prior, PRIOR_CLIP, 1 - PRIOR_CLIP)
    score = PRIOR_WEIGHT * np.log(p / (1 - p)) + COLOUR_WEIGHT * np.clip(evidence, -10, 10)
    region = np.where(score > 0, cv2.GC_PR_FGD, cv2.GC_PR_BGD).astype(np.uint8)
    radius = max(1, round(CORE_EROSION * min(x1 - x0, y1 - y0)))
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    core = cv2.erode((prior >= SURE_FG_PRIOR).astype(np.uint8), kernel) > 0
    region[core & (evidence > 0)] = cv2.GC_FGD
    out = labels.copy()
    inside = out[y0:y1, x0:x1]
    free = inside != cv2.GC_BGD  # accepted animals stay excluded
    inside[free] = region[free]
    return out

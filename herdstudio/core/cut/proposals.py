"""Proposing the rest of the herd: boxes where an animal like the accepted ones may stand.

After one or more accepted cut-outs, ``propose_boxes`` finds boxes of the photo that
look like them, in three steps:

- **evidence** (``proposal_color.likelihood``): a colour histogram of the accepted
  animals' pixels back-projected onto the photo, a per-pixel log likelihood ratio;
- **matching**: each accepted silhouette (and its mirror image), at ``SCALES`` of its
  size, is matched against that evidence as a ringed zero-sum template
  (``proposal_color.match``): a box scores high where animal-coloured pixels take the
  animal's shape *and* stop at its outline, so a box straddling two animals or cutting a
  piece out of a larger animal-coloured region (a tree behind elephants) scores low.
  Scores are relative to the accepted animal's own score at its own place (1: as good as
  the example), times a soft size prior (``SIZE_SIGMA``). The accepted box's gradient
  pattern is matched the same way (``proposal_edges.edge_matches``, colour-blind, weight
  ``EDGE_WEIGHT``), so an animal coloured otherwise is a candidate too;
- **checking**: the boxes left by a lenient non-maximum suppression (``NMS_IOU``: the
  animals of a herd overlap, and an animal's best box is often a few pixels off) are
  reweighed by the similarity of their gradient orientations to the example's
  (``proposal_check.edge_similarity``, centred HOG, colour-blind, to ``EDGE_POWER``); the
  best ``REFINED`` are each checked with a cheap cut (``proposal_check.refine_box``): a
  box the cut agrees with (IoU ``AGREE``) snaps to the cut's box and is reweighed there;
  one the cut spills past or shrinks inside (a pier, a shadow, part of a tree) goes;
  then one box per animal (``FINAL_IOU``, ``CONTAIN``: no box over a part of a better
  one), down to ``RELATIVE_SCORE`` of the best.

Nothing is proposed over existing snapshots (a box more than ``MAX_COVERED`` covered by
accepted pixels is dropped) or where the user dismissed a proposal. The work runs on the
photo reduced so that its longer side is ``WORK_SIDE`` pixels, so a 24 MP photo costs
what a small one does. Tuned on the COCO train herd photos (benchmarks/bench_herd_cut.py).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from herdstudio.core.cut.cleanup import crop_to_mask
from herdstudio.core.cut.initial import shrink
from herdstudio.core.cut.proposal_check import (
    edge_descriptors,
    edge_similarity,
    hog_window,
    refine_box,
)
from herdstudio.core.cut.proposal_color import likelihood, match, score_at
from herdstudio.core.cut.proposal_edges import edge_matches, orientation_channels
from herdstudio.core.cut.shape_prior import Member
from herdstudio.core.project.model import Progress

WORK_SIDE = 640
"""Longest side of the reduced photo the matching runs on."""
SCALES = tuple(float(v) for v in np.geomspace(0.3, 3.0, 15))
"""Template scales relative to each accepted animal's own size (animals further back are
smaller, nearer ones larger)."""
SIZE_SIGMA = 1.0
"""Spread of the size prior exp(-ln(scale)^2 / (2 sigma^2)), in natural-log units."""
NMS_IOU = 0.6
"""IoU over which the weaker of two matched boxes goes (lenient: the animals of a herd
overlap, and the best-scoring box of an animal is often a few pixels off)."""
FINAL_IOU = 0.5
"""The same, for the checked (snapped) boxes."""
MAX_COVERED = 0.35
"""A box more covered than this by accepted animals' pixels is not proposed."""
MIN_OWN = 0.1
"""An accepted animal whose own score (its mean colour evidence over its surround's, log
units) is under this does not stand out by colour, and is not matched (a flat photo)."""
MIN_SCORE = 0.25
"""Lowest score (the match relative to the accepted animal's own) a proposal may have."""
REFINED = 15
"""The best this many candidates (after the edge check) are checked with a cheap cut."""
RELATIVE_SCORE = 0.35
"""Proposals scoring (after both checks) under this share of the best are not shown."""
AGREE = 0.4
"""A candidate is kept, snapped to its cut's box, only when the two boxes' IoU is at least
this: an animal's cut fits its box; a cut of a patch of animal colour (a pier, a shadow,
part of a larger animal) spills past it or shrinks."""
EDGE_POWER = 0.5
"""A score is times the edge similarity to this power."""
CONTAIN = 0.5
"""Of two boxes whose intersection covers this share of the smaller one, only the better
is kept (one box per animal: no box over a part of a proposed animal)."""
MAX_PROPOSALS = 30
MIN_TEMPLATE = 6
"""Templates smaller than this (working pixels, shorter side) are skipped."""
CANDIDATES = 80
"""Boxes kept after the first non-maximum suppression."""
EDGE_WEIGHT = 1.0
"""Weight of a colour-blind candidate's score (``proposal_edges``) against a colour one's."""

Box = tuple[int, int, int, int]


@dataclass(frozen=True)
class Proposal:
    """A box where an animal may be, and its score.

    Attributes
    ----------
    bbox : (x, y, w, h) tuple of int
        Photo pixels.
    score : float
        The match relative to the accepted animal's own (1: as good as the example), times
        the size prior and its edge similarity to the example (0-1) to ``EDGE_POWER``; it
        can exceed 1.
    """

    bbox: Box
    score: float


@dataclass(frozen=True, eq=False)
class _Example:
    """An accepted animal's silhouette (float32 0/1, tight), its working-pixel box, its
    own match score there, and its HOG window and descriptors (``edge_similarity``)."""

    silhouette: np.ndarray
    box: Box
    own: float
    window: tuple[int, int]
    edges: tuple[np.ndarray, np.ndarray] | None


def _intersection(a: Sequence[float], b: Sequence[float]) -> float:
    ix = max(0.0, min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1]))
    return ix * iy


def box_iou(a: Sequence[float], b: Sequence[float]) -> float:
    """Intersection over union of two (x, y, w, h) boxes.

    Parameters
    ----------
    a, b : (x, y, w, h) sequence of float

    Returns
    -------
    float
        In [0, 1]; 0 when both boxes are empty.

    Examples
    --------
    >>> box_iou((0, 0, 4, 4), (2, 0, 4, 4))
    0.3333333333333333
    """
    inter = _intersection(a, b)
    union = a[2] * a[3] + b[2] * b[3] - inter
    return float(inter / union) if union > 0 else 0.0


def _nms(items: list[tuple], limit: int, iou: float, contain: float = 1.1) -> list[tuple]:
    """Greedy non-maximum suppression of (score, box, ...) tuples, best first: a box
    overlapping a better one by ``iou`` (IoU) or by ``contain`` of the smaller one's area
    goes."""
    ranked = sorted(items, key=lambda b: -b[0])
    boxes = np.array([item[1] for item in ranked], np.float64).reshape(-1, 4)
    x0, y0 = boxes[:, 0], boxes[:, 1]
    x1, y1 = x0 + boxes[:, 2], y0 + boxes[:, 3]
    area = boxes[:, 2] * boxes[:, 3]
    alive = np.ones(len(ranked), bool)
    kept: list[tuple] = []
    for k, item in enumerate(ranked):
        if not alive[k]:
            continue
        kept.append(item)
        if len(kept) == limit:
            break
        inter = np.clip(np.minimum(x1, x1[k]) - np.maximum(x0, x0[k]), 0, None) * np.clip(
            np.minimum(y1, y1[k]) - np.maximum(y0, y0[k]), 0, None
        )
        union = area + area[k] - inter
        smaller = np.maximum(1e-9, np.minimum(area, area[k]))
        alive &= (inter < iou * union) & (inter < contain * smaller)
    return kept


def _examples(
    members: Sequence[Member], evidence: np.ndarray, gray: np.ndarray, scale: float
) -> list[_Example]:
    """The members that stand out from their surround by colour (own score at least
    ``MIN_OWN``), as templates in working pixels."""
    out = []
    for member in members:
        mask, (x, y, w, h) = crop_to_mask(member.mask, offset=member.bbox[:2])
        box = (
            round(x * scale),
            round(y * scale),
            max(1, round(w * scale)),
            max(1, round(h * scale)),
        )
        # at most twice the working size: a 24 MP cut-out is not resized at every scale
        side = (min(w, 2 * box[2]), min(h, 2 * box[3]))
        silhouette = cv2.resize(mask.astype(np.float32), side, interpolation=cv2.INTER_AREA)
        own = score_at(evidence, silhouette, box)
        if own >= MIN_OWN:
            window = hog_window(box)
            out.append(_Example(silhouette, box, own, window, edge_descriptors(gray, box, window)))
    return out


def _candidates(
    evidence: np.ndarray,
    taken: np.ndarray,
    examples: Sequence[_Example],
    progress: Progress | None,
) -> list[tuple[float, Box, np.ndarray, _Example]]:
    """Every template's peaks as (score, box in working pixels, silhouette as matched,
    the example matched)."""
    height, width = evidence.shape
    integral = cv2.integral(taken.astype(np.uint8))
    jobs = [(e, f, flip) for e in examples for f in SCALES for flip in (False, True)]
    out: list[tuple[float, Box, np.ndarray, _Example]] = []
    for done, (example, factor, flip) in enumerate(jobs, start=1):
        if progress is not None:
            progress(done, len(jobs))
        tw, th = round(example.box[2] * factor), round(example.box[3] * factor)
        if min(tw, th) < MIN_TEMPLATE or tw > 1.3 * width or th > 1.3 * height:
            continue
        weight = float(np.exp(-(np.log(factor) ** 2) / (2 * SIZE_SIGMA**2)))
        shape = np.ascontiguousarray(example.silhouette[:, ::-1]) if flip else example.silhouette
        for value, (x, y) in match(evidence, shape, (tw, th)):
            x0, y0 = max(0, round(x)), max(0, round(y))
            x1, y1 = min(width, round(x + tw)), min(height, round(y + th))
            if x1 - x0 < MIN_TEMPLATE or y1 - y0 < MIN_TEMPLATE:
                continue
            covered = integral[y1, x1] - integral[y0, x1] - integral[y1, x0] + integral[y0, x0]
            if covered <= MAX_COVERED * (x1 - x0) * (y1 - y0):
                box = (x0, y0, x1 - x0, y1 - y0)
                out.append((value / example.own * weight, box, shape, example))
    return out


def _edge_candidates(
    gray: np.ndarray, taken: np.ndarray, examples: Sequence[_Example]
) -> list[tuple[float, Box, np.ndarray, _Example]]:
    """Candidates from ``proposal_edges.edge_matches`` (colour-blind), in the form of
    ``_candidates``: score ``EDGE_WEIGHT`` times the centred cosine times the size prior."""
    channels = orientation_channels(gray)
    integral = cv2.integral(taken.astype(np.uint8))
    out = []
    for example in examples:
        mirror = np.ascontiguousarray(example.silhouette[:, ::-1])
        for value, box, factor, flip in edge_matches(channels, example.box, SCALES):
            if _covered(integral, box) <= MAX_COVERED:
                weight = float(np.exp(-(np.log(factor) ** 2) / (2 * SIZE_SIGMA**2)))
                shape = mirror if flip else example.silhouette
                out.append((EDGE_WEIGHT * value * weight, box, shape, example))
    return out


def _covered(integral: np.ndarray, box: Box) -> float:
    """The share of ``box`` (working pixels) that accepted animals' pixels cover."""
    x0, y0 = max(0, box[0]), max(0, box[1])
    x1 = min(integral.shape[1] - 1, box[0] + box[2])
    y1 = min(integral.shape[0] - 1, box[1] + box[3])
    if x1 <= x0 or y1 <= y0:
        return 1.0
    inside = integral[y1, x1] - integral[y0, x1] - integral[y1, x0] + integral[y0, x0]
    return float(inside) / ((x1 - x0) * (y1 - y0))


def _edges(gray: np.ndarray, box: Box, example: _Example) -> float:
    """``edge_similarity`` of ``box`` to the example's to ``EDGE_POWER`` (1 for an example
    without one)."""
    if example.edges is None:
        return 1.0
    return edge_similarity(gray, box, example.window, example.edges) ** EDGE_POWER


def _checked(
    small: np.ndarray,
    gray: np.ndarray,
    taken: np.ndarray,
    candidates: list[tuple[float, Box, np.ndarray, _Example]],
    min_score: float,
) -> list[tuple[float, Box]]:
    """The candidates at least ``min_score``, each times its edge similarity to its
    example; the best ``REFINED`` of these that a cheap cut agrees with, snapped to the
    cut and reweighed there; then one box per animal, down to ``RELATIVE_SCORE`` of the
    best (see the module docstring)."""
    scored = []
    for score, box, shape, example in _nms(candidates, CANDIDATES, NMS_IOU):
        if score >= min_score:
            scored.append((score * _edges(gray, box, example), score, box, shape, example))
    scored.sort(key=lambda c: -c[0])
    integral = cv2.integral(taken.astype(np.uint8))
    out = []
    for _, score, box, shape, example in scored[:REFINED]:
        refined = refine_box(small, box, shape)
        if refined is None:
            continue
        snapped = tuple(max(1, round(v)) if i > 1 else round(v) for i, v in enumerate(refined))
        if box_iou(snapped, box) >= AGREE and _covered(integral, snapped) <= MAX_COVERED:
            out.append((score * _edges(gray, snapped, example), snapped))
    out = _nms(out, len(out), FINAL_IOU, CONTAIN)
    return [c for c in out if c[0] >= RELATIVE_SCORE * out[0][0]] if out else []


def _taken(members: Sequence[Member], size: tuple[int, int], scale: float) -> np.ndarray:
    """The accepted animals' pixels on the working photo of ``size`` (w, h), bool; each
    mask is reduced alone, so a 24 MP photo costs no full-size canvas."""
    taken = np.zeros((size[1], size[0]), bool)
    for member in members:
        x, y, w, h = member.bbox
        x0, y0 = int(x * scale), int(y * scale)
        x1 = min(size[0], max(x0 + 1, round((x + w) * scale)))
        y1 = min(size[1], max(y0 + 1, round((y + h) * scale)))
        if x1 <= x0 or y1 <= y0:
            continue
        mask = member.mask.astype(np.uint8) * 255
        reduced = cv2.resize(mask, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA) > 127
        taken[y0:y1, x0:x1] |= reduced
    return taken


def propose_boxes(
    image: np.ndarray,
    members: Sequence[Member],
    *,
    dismissed: Sequence[Box] = (),
    limit: int = MAX_PROPOSALS,
    min_score: float = MIN_SCORE,
    progress: Progress | None = None,
) -> list[Proposal]:
    """Boxes of other animals like ``members`` in ``image``, best first.

    Parameters
    ----------
    image : (H, W, 3) or (H, W, 4) uint8 ndarray
        The photo, RGB (an alpha channel is ignored).
    members : sequence of Member
        The view's accepted cut-outs; empty masks are ignored.
    dismissed : sequence of (x, y, w, h) tuple of int
        Boxes the user said no to: a box with an IoU of 0.5 or more with one is not
        proposed.
    limit : int
        At most this many proposals.
    min_score : float
        The lowest score a candidate may have.
    progress : callable ``(done, total) -> None``, optional
        Called before each colour template is matched (per member standing out by
        colour, scale and facing); may raise ``Cancelled``.

    Returns
    -------
    list of Proposal
        ``[]`` without a member holding a pixel.
    """
    members = [m for m in members if m.mask.any()]
    if not members:
        return []
    height, width = image.shape[:2]
    scale = min(1.0, WORK_SIDE / max(height, width))
    size = (max(1, round(width * scale)), max(1, round(height * scale)))
    small = np.ascontiguousarray(shrink(image, size)[:, :, :3])
    lab = cv2.cvtColor(cv2.GaussianBlur(small, (3, 3), 0), cv2.COLOR_RGB2LAB)
    taken_small = _taken(members, size, scale)
    evidence = likelihood(lab, taken_small)
    gray = cv2.cvtColor(small, cv2.COLOR_RGB2GRAY)
    examples = _examples(members, evidence, gray, scale)
    evidence[taken_small] = -2.0  # an accepted animal is no place for another
    candidates = _candidates(evidence, taken_small, examples, progress)
    candidates += _edge_candidates(gray, taken_small, examples)
    out = []
    for score, (x, y, w, h) in _checked(small, gray, taken_small, candidates, min_score):
        box = (round(x / scale), round(y / scale), round(w / scale), round(h / scale))
        if any(box_iou(box, d) >= 0.5 for d in dismissed):
            continue
        out.append(Proposal(box, score))
        if len(out) == limit:
            break
    return out

"""Proposing the rest of the herd: boxes where an animal like the accepted ones may stand.

After one or more accepted cut-outs, ``propose_boxes`` scores boxes of the photo by how
well they match the accepted animals, at several scales:

- **appearance**: a colour histogram (Lab a/b and L, ``BINS``) of each accepted animal's
  pixels back-projected onto the photo gives a per-pixel animal likelihood ratio against
  the photo's overall colours;
- **silhouette**: each accepted mask (and its mirror image), scaled by ``SCALES``, is
  correlated with that likelihood map (``cv2.matchTemplate``, normalised cross
  correlation of the zero-mean silhouette), so a box scores high where animal-coloured
  pixels take the animal's shape;

then non-maximum suppression (``NMS_IOU``) and nothing over existing snapshots (a box
whose area is more than ``MAX_COVERED`` covered by accepted pixels is dropped). The work
runs on the photo reduced so that its longer side is ``WORK_SIDE`` pixels, so a 24 MP
photo costs what a small one does.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from herdstudio.core.cut.cleanup import crop_to_mask
from herdstudio.core.cut.shape_prior import Member
from herdstudio.core.project.model import Progress

WORK_SIDE = 640
"""Longest side of the reduced photo the matching runs on."""
SCALES = (0.4, 0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5)
"""Template scales relative to each accepted animal's own size."""
SIZE_SIGMA = 0.4
"""Spread of the size prior, in natural-log units of the scale factor."""
BINS = 16
NMS_IOU = 0.3
MAX_COVERED = 0.35
"""A box more covered than this by accepted animals' pixels is not proposed."""
MIN_SCORE = 1.0
"""Lowest normalised correlation a proposal may have."""
RELATIVE_SCORE = 0.6
"""Proposals scoring under this share of the best one are not shown."""
MAX_PROPOSALS = 30
MIN_TEMPLATE = 6
"""Templates smaller than this (working pixels, shorter side) are skipped."""

Box = tuple[int, int, int, int]


@dataclass(frozen=True)
class Proposal:
    """A box (x, y, w, h) in photo pixels where an animal may be, and its score (0-1)."""

    bbox: Box
    score: float


def _likelihood(lab: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """log(p(colour | animal) / p(colour)) per pixel, float32, from Lab histograms."""
    channels, sizes, ranges = [0, 1, 2], [BINS // 2, BINS, BINS], [0, 256, 0, 256, 0, 256]
    animal = cv2.calcHist([lab], channels, inside.astype(np.uint8), sizes, ranges)
    photo = cv2.calcHist([lab], channels, None, sizes, ranges)
    animal /= max(1.0, float(animal.sum()))
    photo /= max(1.0, float(photo.sum()))
    ratio = np.log((animal + 1e-4) / (photo + 1e-4)).astype(np.float32)
    bins = (lab.astype(np.int32) * np.array(sizes) // 256).reshape(-1, 3)
    return ratio[bins[:, 0], bins[:, 1], bins[:, 2]].reshape(lab.shape[:2])


def _nms(boxes: list[tuple[float, Box]], limit: int) -> list[tuple[float, Box]]:
    kept: list[tuple[float, Box]] = []
    for score, box in sorted(boxes, key=lambda b: -b[0]):
        if all(box_iou(box, other) < NMS_IOU for _, other in kept):
            kept.append((score, box))
            if len(kept) == limit:
                break
    return kept


def box_iou(a: Sequence[float], b: Sequence[float]) -> float:
    """Intersection over union of two (x, y, w, h) boxes."""
    ix = max(0.0, min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = a[2] * a[3] + b[2] * b[3] - inter
    return float(inter / union) if union > 0 else 0.0


def _templates(members: Sequence[Member], scale: float) -> list[tuple[np.ndarray, float]]:
    """Zero-mean float32 silhouettes of the members at every scale, and mirrored, each
    with its size weight exp(-ln(factor)^2 / (2 SIZE_SIGMA^2)) (herds vary little)."""
    out = []
    for member in members:
        mask, _ = crop_to_mask(member.mask)
        for factor in SCALES:
            w = round(mask.shape[1] * scale * factor)
            h = round(mask.shape[0] * scale * factor)
            if min(w, h) < MIN_TEMPLATE:
                continue
            small = cv2.resize(mask.astype(np.float32), (w, h), interpolation=cv2.INTER_AREA)
            small -= small.mean()
            small /= max(1e-6, float(np.abs(small).sum()) / 2)
            weight = float(np.exp(-(np.log(factor) ** 2) / (2 * SIZE_SIGMA**2)))
            out += [(small, weight), (small[:, ::-1].copy(), weight)]
    return out


def propose_boxes(
    image: np.ndarray,
    members: Sequence[Member],
    *,
    dismissed: Sequence[Box] = (),
    limit: int = MAX_PROPOSALS,
    min_score: float = MIN_SCORE,
    progress: Progress | None = None,
) -> list[Proposal]:
    """Boxes of other animals like ``members`` in ``image`` (uint8 RGB), best first.

    ``dismissed`` boxes (the user said no) are not proposed again. Returns [] without
    members.
    """
    members = [m for m in members if m.mask.any()]
    if not members:
        return []
    height, width = image.shape[:2]
    scale = min(1.0, WORK_SIDE / max(height, width))
    size = (max(1, round(width * scale)), max(1, round(height * scale)))
    small = cv2.resize(np.ascontiguousarray(image[:, :, :3]), size, interpolation=cv2.INTER_AREA)
    lab = cv2.cvtColor(cv2.GaussianBlur(small, (3, 3), 0), cv2.COLOR_RGB2LAB)
    taken = np.zeros((height, width), np.uint8)
    for member in members:
        x, y, w, h = member.bbox
        taken[y : y + h, x : x + w] |= member.mask.astype(np.uint8)
    taken_small = cv2.resize(taken * 255, size, interpolation=cv2.INTER_AREA) > 127
    evidence = _likelihood(lab, taken_small)
    evidence[taken_small] = -2.0  # an accepted animal is no place for another
    integral = cv2.integral(taken_small.astype(np.uint8))
    templates = _templates(members, scale)
    candidates: list[tuple[float, Box]] = []
    for done, (template, weight) in enumerate(templates, start=1):
        th, tw = template.shape
        if th >= size[1] or tw >= size[0]:
            continue
        response = cv2.matchTemplate(evidence, template, cv2.TM_CCORR)
        response = np.nan_to_num(response, nan=-1.0) * weight
        peaks = response == cv2.dilate(response, np.ones((5, 5), np.uint8))
        ys, xs = np.nonzero(peaks & (response >= min_score))
        for y, x in zip(ys, xs, strict=True):
            covered = (
                integral[y + th, x + tw]
                - integral[y, x + tw]
                - integral[y + th, x]
                + integral[y, x]
            )
            if covered <= MAX_COVERED * th * tw:
                candidates.append((float(response[y, x]), (int(x), int(y), tw, th)))
        if progress is not None:
            progress(done, len(templates))
    out = []
    kept = _nms(candidates, limit * 4)
    floor = RELATIVE_SCORE * kept[0][0] if kept else 0.0
    for score, (x, y, w, h) in kept:
        if score < floor:
            break
        box = (round(x / scale), round(y / scale), round(w / scale), round(h / scale))
        if any(box_iou(box, d) >= 0.5 for d in dismissed):
            continue
        out.append(Proposal(box, score))
        if len(out) == limit:
            break
    return out

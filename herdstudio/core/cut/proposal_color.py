"""Colour evidence and ringed silhouette templates: the colour half of the proposals.

``likelihood`` back-projects a colour histogram (Lab, ``BINS``) of the accepted animals'
pixels onto the photo as a per-pixel log likelihood ratio, animal against the photo's
overall colours. ``match`` slides a silhouette over that evidence as a zero-sum template:
+ over the silhouette, - over the gaps of its box (``GAP_WEIGHT``) and over a surround
ring (``RING``), so a box scores high where animal-coloured pixels take the animal's shape
*and* stop at its outline. Templates are matched on the evidence reduced so the template
is ``MATCH_SIDE`` pixels, so every scale costs alike. ``score_at`` is the same score at
one given box (an accepted animal's own, the reference of ``proposals.propose_boxes``).
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

MATCH_SIDE = 24
"""Templates are matched on the evidence reduced so their shorter side is at most this."""
RING = 0.25
"""Width of a template's surround ring, as a share of its shorter side."""
GAP_WEIGHT = 0.2
"""Share of a template's negative weight on its box outside the silhouette (the rest is
on the surround ring)."""
OUTSIDE = 0.3
"""How far (share of the template's size) a box may reach past the photo's border."""
BINS = 16
PEAKS_PER_TEMPLATE = 20


def likelihood(lab: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """log(p(colour | animal) / p(colour)) per pixel, from Lab histograms.

    Parameters
    ----------
    lab : (H, W, 3) uint8 ndarray
        The reduced photo in OpenCV's 8-bit Lab.
    inside : (H, W) bool ndarray
        The accepted animals' pixels.

    Returns
    -------
    (H, W) float32 ndarray
        Positive where a colour is commoner on the animals than on the photo.
    """
    channels, sizes, ranges = [0, 1, 2], [BINS // 2, BINS, BINS], [0, 256, 0, 256, 0, 256]
    animal = cv2.calcHist([lab], channels, inside.astype(np.uint8), sizes, ranges)
    photo = cv2.calcHist([lab], channels, None, sizes, ranges)
    animal /= max(1.0, float(animal.sum()))
    photo /= max(1.0, float(photo.sum()))
    ratio = np.log((animal + 1e-4) / (photo + 1e-4)).astype(np.float32)
    bins = (lab.astype(np.int32) * np.array(sizes) // 256).reshape(-1, 3)
    return ratio[bins[:, 0], bins[:, 1], bins[:, 2]].reshape(lab.shape[:2])


def _ringed(silhouette: np.ndarray) -> tuple[np.ndarray, int]:
    """The zero-sum template of a silhouette (see the module docstring), and its ring width."""
    h, w = silhouette.shape
    pad = max(1, round(RING * min(h, w)))
    inside = np.pad(silhouette, pad)
    ring = np.pad(np.zeros_like(silhouette), pad, constant_values=1.0)
    gaps = 1.0 - inside - ring
    template = inside / max(1e-6, float(inside.sum()))
    template -= GAP_WEIGHT * gaps / max(1e-6, float(gaps.sum()))
    template -= (1 - GAP_WEIGHT) * ring / max(1e-6, float(ring.sum()))
    return template.astype(np.float32), pad


def _reduced(
    evidence: np.ndarray, silhouette: np.ndarray, size: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray, int, float, float]:
    """Evidence and ringed template reduced so the template (``size`` w, h working pixels)
    is about ``MATCH_SIDE``: evidence, template, ring width, and the reduction (x, y)."""
    tw, th = size
    r = min(1.0, MATCH_SIDE / max(1, min(tw, th)))
    mw, mh = max(3, round(tw * r)), max(3, round(th * r))
    sx, sy = tw / mw, th / mh
    eh, ew = evidence.shape
    small = cv2.resize(
        evidence, (max(1, round(ew / sx)), max(1, round(eh / sy))), interpolation=cv2.INTER_AREA
    )
    template, pad = _ringed(cv2.resize(silhouette, (mw, mh), interpolation=cv2.INTER_AREA))
    return small, template, pad, sx, sy


def match(
    evidence: np.ndarray, silhouette: np.ndarray, size: tuple[int, int]
) -> list[tuple[float, tuple[float, float]]]:
    """The best local maxima of the ringed template's score over the evidence.

    Parameters
    ----------
    evidence : (H, W) float32 ndarray
        From ``likelihood``.
    silhouette : (h, w) float32 ndarray
        In [0, 1].
    size : (w, h) tuple of int
        The template's box in working pixels.

    Returns
    -------
    list of (score, (x, y)) tuple
        At most ``PEAKS_PER_TEMPLATE``, best first, positive scores only; (x, y) is the
        box's origin in working pixels and may lie up to ``OUTSIDE`` of the box past the
        photo's border. Empty when the template does not fit.
    """
    small, template, pad, sx, sy = _reduced(evidence, silhouette, size)
    mh, mw = template.shape[0] - 2 * pad, template.shape[1] - 2 * pad
    bx, by = pad + round(OUTSIDE * mw), pad + round(OUTSIDE * mh)
    padded = cv2.copyMakeBorder(small, by, by, bx, bx, cv2.BORDER_CONSTANT, value=0.0)
    if template.shape[0] > padded.shape[0] or template.shape[1] > padded.shape[1]:
        return []
    response = cv2.matchTemplate(padded, template, cv2.TM_CCORR)
    peaks = response == cv2.dilate(response, np.ones((3, 3), np.uint8))
    ys, xs = np.nonzero(peaks & (response > 0))
    values = response[ys, xs]
    order = np.argsort(-values)[:PEAKS_PER_TEMPLATE]
    return [(float(values[k]), ((xs[k] - bx + pad) * sx, (ys[k] - by + pad) * sy)) for k in order]


def score_at(evidence: np.ndarray, silhouette: np.ndarray, box: Sequence[int]) -> float:
    """The template's score with the silhouette stretched over ``box``.

    Parameters
    ----------
    evidence, silhouette
        As for ``match``.
    box : (x, y, w, h) sequence of int
        Working pixels, on the photo: a box far off its left or top edge is read at
        wrapped (negative) indices.

    Returns
    -------
    float
        As ``match`` scores; 0.0 for a box whose window does not fit the padded evidence.
    """
    x, y, w, h = box
    small, template, pad, sx, sy = _reduced(evidence, silhouette, (w, h))
    margin = max(template.shape)
    padded = cv2.copyMakeBorder(
        small, margin, margin, margin, margin, cv2.BORDER_CONSTANT, value=0.0
    )
    x0, y0 = round(x / sx) - pad + margin, round(y / sy) - pad + margin
    window = padded[y0 : y0 + template.shape[0], x0 : x0 + template.shape[1]]
    return float((window * template).sum()) if window.shape == template.shape else 0.0

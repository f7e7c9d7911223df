"""GrabCut's working image and its starting labels from a rectangle.

Plain GrabCut starts with everything outside the rectangle as sure background and
everything inside as probable foreground, so the first foreground colour model is half
background whenever the animal fills the box loosely (grass between a horse's legs) and the
background model is empty when the box touches the photo's edge. Three changes, measured
in benchmarks/results/grabcut.md:

- a *band* of probable background just inside the rectangle (``BAND_FRACTION`` of its
  width/height per side) gives the background model samples even when the box touches
  the photo's edge;
- *background-like* pixels inside get probable background at the start: those whose
  colour the first background model explains better than its ``NOVELTY_QUANTILE`` of its
  own samples, but at most ``MAX_BACKGROUND_SHARE`` of the inside (the most
  background-like), so the first foreground model is learnt from what is new in the box;
- the working image is edge-preserving smoothed (bilateral) and in CIE Lab, so texture
  (grass, foliage) makes tighter colour clusters and distances are closer to perceived ones.

If GrabCut still finds (almost) nothing, ``core_labels`` seeds a sure-foreground ellipse
at the rectangle's centre for one more try: a rectangle means an animal is there.
"""

from __future__ import annotations

import cv2
import numpy as np

BAND_FRACTION = 0.05
NOVELTY_QUANTILE = 0.1
MAX_BACKGROUND_SHARE = 0.5
CORE_FRACTION = 0.2
BILATERAL = (7, 30.0, 5.0)
"""Diameter, colour sigma and space sigma of the smoothing, in working pixels."""

BoxXYXY = tuple[int, int, int, int]


SHRINK_SAMPLES = 4
"""A much larger image is first sampled at this many pixels per output pixel and side."""


def shrink(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """``image`` reduced to ``size`` (w, h) by area averaging; from more than twice
    ``SHRINK_SAMPLES`` times larger, over every k-th pixel, at least that many per output
    pixel and side (16 or more per pixel: a 24 MP crop in ~10 ms instead of ~70 ms).

    Parameters
    ----------
    image : (H, W) or (H, W, C) uint8 ndarray
    size : tuple of int
        The output's width and height, at most the image's.

    Returns
    -------
    (h, w) or (h, w, C) uint8 ndarray
    """
    width, height = size
    n = SHRINK_SAMPLES
    rows, cols = image.shape[:2]
    if cols >= 2 * n * width and rows >= 2 * n * height:  # every k-th pixel, centred
        ky, kx = rows // (n * height), cols // (n * width)
        image = np.ascontiguousarray(image[ky // 2 :: ky, kx // 2 :: kx])
    return cv2.resize(image, size, interpolation=cv2.INTER_AREA)


def working_image(crop: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """The crop (RGB or RGBA) at ``size`` (w, h), smoothed, as 8-bit CIE Lab.

    Parameters
    ----------
    crop : (h, w, 3) or (h, w, 4) uint8 ndarray
        RGB; an alpha channel is ignored.
    size : (w, h) tuple of int
        Reduced with ``shrink`` when different from the crop's.

    Returns
    -------
    (size h, size w, 3) uint8 ndarray
        OpenCV's 8-bit Lab, bilaterally smoothed (``BILATERAL``).
    """
    if (crop.shape[1], crop.shape[0]) != size:
        crop = shrink(crop, size)
    rgb = np.ascontiguousarray(crop[:, :, :3])
    diameter, sigma_color, sigma_space = BILATERAL
    smooth = cv2.bilateralFilter(rgb, diameter, sigma_color, sigma_space)
    return cv2.cvtColor(smooth, cv2.COLOR_RGB2LAB)


def rect_labels(shape: tuple[int, int], box: BoxXYXY) -> np.ndarray:
    """GrabCut start labels for a box: sure background outside, a band, probable foreground.

    Parameters
    ----------
    shape : (h, w) tuple of int
        The working image's.
    box : (x0, y0, x1, y1) tuple of int
        Working pixels.

    Returns
    -------
    (h, w) uint8 ndarray
        ``GC_BGD`` outside ``box``, ``GC_PR_BGD`` in a band of ``BAND_FRACTION`` (at least
        one pixel) inside its border, ``GC_PR_FGD`` within; all of ``box`` is ``GC_PR_FGD``
        when it is too thin for a band.
    """
    x0, y0, x1, y1 = box
    labels = np.full(shape, cv2.GC_BGD, np.uint8)
    labels[y0:y1, x0:x1] = cv2.GC_PR_BGD
    bx = max(1, round(BAND_FRACTION * (x1 - x0)))
    by = max(1, round(BAND_FRACTION * (y1 - y0)))
    if x1 - x0 > 2 * bx and y1 - y0 > 2 * by:
        labels[y0 + by : y1 - by, x0 + bx : x1 - bx] = cv2.GC_PR_FGD
    else:  # too thin for a band: the whole inside is probable foreground
        labels[y0:y1, x0:x1] = cv2.GC_PR_FGD
    return labels


def core_labels(labels: np.ndarray, box: BoxXYXY) -> np.ndarray:
    """A copy of ``labels`` with a sure-foreground ellipse at the centre of ``box``.

    Parameters
    ----------
    labels : (h, w) uint8 ndarray
        GrabCut label codes.
    box : (x0, y0, x1, y1) tuple of int
        Working pixels; the ellipse's axes are ``CORE_FRACTION`` of its size.

    Returns
    -------
    (h, w) uint8 ndarray
    """
    x0, y0, x1, y1 = box
    out = labels.copy()
    center = (round((x0 + x1 - 1) / 2), round((y0 + y1 - 1) / 2))
    axes = (
        max(1, round(CORE_FRACTION * (x1 - x0) / 2)),
        max(1, round(CORE_FRACTION * (y1 - y0) / 2)),
    )
    cv2.ellipse(out, center, axes, 0, 0, 360, cv2.GC_FGD, -1)
    return out


def gmm_log_likelihood(model: np.ndarray, pixels: np.ndarray) -> np.ndarray:
    """log p(pixel) of each pixel under an OpenCV GrabCut colour model.

    Parameters
    ----------
    model : (1, 65) float64 ndarray
        5 weights, 5 means, 5 covariances, as ``cv2.grabCut`` stores them.
    pixels : (N, 3) ndarray
        Colours in the model's space (the working image's Lab).

    Returns
    -------
    (N,) float32 ndarray
        All ``-inf`` for an unfitted model (no positive weight).
    """
    flat = np.asarray(model, np.float64).ravel()
    k = 5
    weights, means = flat[:k], flat[k : 4 * k].reshape(k, 3)
    covs = flat[4 * k :].reshape(k, 3, 3) + np.eye(3) * 1e-2
    x = np.asarray(pixels, np.float32).reshape(-1, 1, 3)
    terms = []
    for weight, mean, cov in zip(weights, means, covs, strict=True):
        if weight <= 0:
            continue
        whiten = np.linalg.inv(np.linalg.cholesky(cov))
        affine = np.hstack([whiten, -(whiten @ mean)[:, None]]).astype(np.float32)
        z = cv2.transform(x, affine).reshape(-1, 3)
        log_norm = np.log(weight) - 0.5 * (np.linalg.slogdet(cov)[1] + 3 * np.log(2 * np.pi))
        terms.append(np.float32(log_norm) - 0.5 * np.einsum("ni,ni->n", z, z))
    if not terms:  # an unfitted model
        return np.full(len(x), -np.inf, np.float32)
    stacked = np.array(terms)
    top = stacked.max(axis=0)
    return top + np.log(np.exp(stacked - top).sum(axis=0))


def mark_background_like(
    labels: np.ndarray, work: np.ndarray, bgd_model: np.ndarray, free: np.ndarray
) -> np.ndarray:
    """``labels`` with its most background-like free probable-foreground pixels as background.

    See the module docstring: a pixel becomes ``GC_PR_BGD`` when the background model
    explains it better than the ``NOVELTY_QUANTILE`` of the background pixels, and only
    the ``MAX_BACKGROUND_SHARE`` most background-like of the candidates can.

    Parameters
    ----------
    labels : (h, w) uint8 ndarray
        GrabCut label codes.
    work : (h, w, 3) uint8 ndarray
        The working image.
    bgd_model : (1, 65) float64 ndarray
        GrabCut's background model fitted to ``labels``.
    free : (h, w) bool ndarray
        The pixels that may change.

    Returns
    -------
    (h, w) uint8 ndarray
        A copy; unchanged when there is no candidate, no background pixel, or the model is
        unfitted.
    """
    inside = free & (labels == cv2.GC_PR_FGD)
    background = (labels == cv2.GC_BGD) | (labels == cv2.GC_PR_BGD)
    if not inside.any() or not background.any():
        return labels.copy()
    likelihood = gmm_log_likelihood(bgd_model, work.reshape(-1, 3)).reshape(labels.shape)
    if not np.isfinite(likelihood).any():
        return labels.copy()
    threshold = max(
        np.quantile(likelihood[background], NOVELTY_QUANTILE),
        np.quantile(likelihood[inside], 1 - MAX_BACKGROUND_SHARE),
    )
    out = labels.copy()
    out[inside & (likelihood > threshold)] = cv2.GC_PR_BGD
    return out

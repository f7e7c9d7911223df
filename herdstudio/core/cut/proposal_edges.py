"""A colour-blind source of proposal candidates: the accepted animal's gradient pattern.

``proposals.propose_boxes`` finds candidates by colour; an animal of the herd coloured
otherwise (a white sheep beside the black one that was cut) is never among them. Here
the accepted animal's box is described as a grid of cells (``CELLS`` along its longer
side), each a histogram of gradient orientations (``BINS`` unsigned bins, weighted by
gradient magnitude, normalised over its 3x3 neighbourhood: a HOG). The photo is
described the same way at each scale, and the example's grid (and its mirror image) is
slid over it; the score of a place is the centred cosine of the two grids (1: the same
outline, 0: unrelated), so any texture alike scores about 0 and only the animal's
pattern of legs, back and head scores high.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

CELLS = 6
"""Cells along the longer side of the example's box."""
BINS = 9
MIN_CELL = 2.0
"""Scales whose cells would be smaller than this (working pixels) are skipped."""
PEAKS = 12
"""Best local maxima kept per scale and facing."""

Box = tuple[int, int, int, int]


def orientation_channels(gray: np.ndarray) -> np.ndarray:
    """Gradient magnitude split by unsigned orientation, as one integral image per orientation.

    Parameters
    ----------
    gray : (H, W) ndarray
        The reduced photo's luminance, any numeric dtype.

    Returns
    -------
    (BINS, H + 1, W + 1) float64 ndarray
        So any grid of cells costs alike.
    """
    g = gray.astype(np.float32)
    gx = cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=1)
    gy = cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=1)
    magnitude, angle = cv2.cartToPolar(gx, gy)
    bins = np.minimum((np.mod(angle, np.pi) * (BINS / np.pi)).astype(np.int32), BINS - 1)
    planes = np.zeros((BINS, *gray.shape), np.float32)
    np.put_along_axis(planes, bins[None], magnitude[None], axis=0)
    return np.stack([cv2.integral(plane, sdepth=cv2.CV_64F) for plane in planes])


def _cells(integral: np.ndarray, area: Sequence[int], size: tuple[int, int]) -> np.ndarray:
    """The mean orientation channels of ``area`` (x, y, w, h) over a grid of ``size``
    (w, h) cells, (h, w, ``BINS``) float32, each divided by the gradient energy of its
    3x3 neighbourhood."""
    x, y, w, h = area
    xs = np.round(np.linspace(x, x + w, size[0] + 1)).astype(np.int64)
    ys = np.round(np.linspace(y, y + h, size[1] + 1)).astype(np.int64)
    corners = integral[:, ys][:, :, xs]
    sums = corners[:, 1:, 1:] - corners[:, :-1, 1:] - corners[:, 1:, :-1] + corners[:, :-1, :-1]
    cell_area = np.maximum(1, np.diff(ys))[:, None] * np.maximum(1, np.diff(xs))[None, :]
    cells = np.ascontiguousarray((sums / cell_area).transpose(1, 2, 0), dtype=np.float32)
    energy = np.sqrt(cv2.blur(np.ascontiguousarray((cells**2).sum(-1)), (3, 3)))
    return cells / (energy[..., None] + 1e-3 * (float(cells.mean()) + 1e-6))


def _centred_cosine(cells: np.ndarray, template: np.ndarray) -> np.ndarray:
    """The centred cosine of ``template`` with every window of ``cells`` (top-left)."""
    th, tw = template.shape[:2]
    centred = template - template.mean()
    norm = float(np.sqrt((centred**2).sum())) + 1e-9
    response = sum(
        cv2.matchTemplate(
            np.ascontiguousarray(cells[..., k]),
            np.ascontiguousarray(centred[..., k]),
            cv2.TM_CCORR,
        )
        for k in range(BINS)
    )
    kernel = (tw, th)
    rh, rw = response.shape
    total = cv2.boxFilter(cells.sum(-1), -1, kernel, normalize=False, anchor=(0, 0))[:rh, :rw]
    squares = cv2.boxFilter((cells**2).sum(-1), -1, kernel, normalize=False, anchor=(0, 0))
    spread = np.maximum(squares[:rh, :rw] - total**2 / (th * tw * BINS), 1e-9)
    return response / (np.sqrt(spread) * norm)


def edge_matches(
    integral: np.ndarray, box: Sequence[int], scales: Sequence[float]
) -> list[tuple[float, Box, float, bool]]:
    """Places where the gradient pattern of ``box`` recurs, at each scale and mirrored.

    Parameters
    ----------
    integral : (BINS, H + 1, W + 1) float64 ndarray
        ``orientation_channels`` of the photo.
    box : (x, y, w, h) sequence of int
        The example, in working pixels (clipped to the photo).
    scales : sequence of float
        Sizes relative to the example's; a scale whose cells would be under ``MIN_CELL``
        pixels or whose box would exceed 1.3 times the photo is skipped.

    Returns
    -------
    list of (score, box, scale, mirrored) tuple
        The centred cosine (at most 1), the (x, y, w, h) int box in working pixels, the
        scale and whether the mirrored pattern matched; the best ``PEAKS`` positive local
        maxima per scale and facing, in no overall order. Empty for a box with less than
        2 pixels on the photo either way.
    """
    x, y, w, h = box
    height, width = integral.shape[1] - 1, integral.shape[2] - 1
    side = max(w, h) / CELLS
    grid = (max(2, round(w / side)), max(2, round(h / side)))
    x0, y0 = max(0, x), max(0, y)
    w, h = min(width, x + w) - x0, min(height, y + h) - y0
    if w < 2 or h < 2:
        return []
    template = _cells(integral, (x0, y0, w, h), grid)
    mirrored = np.ascontiguousarray(template[:, ::-1][..., ::-1])  # bin k faces bin BINS-1-k
    out: list[tuple[float, Box, float, bool]] = []
    for factor in scales:
        cell = side * factor
        if cell < MIN_CELL or max(w, h) * factor > 1.3 * max(width, height):
            continue
        size = (max(1, round(width / cell)), max(1, round(height / cell)))
        if size[0] < grid[0] or size[1] < grid[1]:
            continue
        cells = _cells(integral, (0, 0, width, height), size)
        sx, sy = width / size[0], height / size[1]
        for flip, pattern in ((False, template), (True, mirrored)):
            response = _centred_cosine(cells, pattern)
            peaks = (response == cv2.dilate(response, np.ones((3, 3), np.uint8))) & (response > 0)
            ys, xs = np.nonzero(peaks)
            values = response[ys, xs]
            for k in np.argsort(-values)[:PEAKS]:
                found = (
                    round(xs[k] * sx),
                    round(ys[k] * sy),
                    round(grid[0] * sx),
                    round(grid[1] * sy),
                )
                out.append((float(values[k]), found, factor, flip))
    return out

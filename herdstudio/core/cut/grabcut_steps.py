"""The steps a GrabCut cut runs, shared by ``segmentation.grabcut`` and ``herd.herd_cut``.

GrabCut's colour models and iterations; the refine of a stored label map; the clean-up of
the final labels; and the way back to a photo-resolution ``CutResult``. A cut is checked
and started by ``grabcut_request.start_cut`` and ended by ``finish_cut`` here, so what
differs between the two cuts is only how the first label map is made (see the two modules'
docstrings). The values these steps pass around are in ``grabcut_work``.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from herdstudio.core.cut import edges as cut_edges
from herdstudio.core.cut.cleanup import clean_mask, crop_to_mask, mask_to_bbox
from herdstudio.core.cut.grabcut_request import CutStart
from herdstudio.core.cut.grabcut_work import Box, CutResult, CutState, Steps, Work
from herdstudio.core.cut.strokes import Stroke, paint_strokes
from herdstudio.core.errors import MaskError

MIN_SAMPLES = 10
CONVERGED = 0.001
"""GrabCut stops iterating early once an iteration flips at most this share of the crop's
pixels (the rest would change next to nothing and cost ~0.1 s each on a 300 px crop)."""

RETRY_ITERATIONS = 3
"""GrabCut iterations of a second try within one cut (the plausibility retry seeded at
the box's centre, the herd cut's reruns): each starts near an answer."""

REFINE_REACH = 0.25
"""A refine changes labels only this far (share of the box's longer side) from its strokes."""


def _check_samples(labels: np.ndarray) -> None:
    """GrabCut's k-means needs a few pixels on each side; say what to do when not."""
    foreground = int(np.count_nonzero(labels & 1))
    if foreground < MIN_SAMPLES:
        raise MaskError(
            "nothing inside the rectangle can be foreground: "
            "remove some background strokes or draw a larger rectangle"
        )
    if labels.size - foreground < MIN_SAMPLES:
        raise MaskError(
            "nothing is left as background: "
            "leave room around the animal or remove some foreground strokes"
        )


def iterate(
    work: Work,
    labels: np.ndarray,
    models: tuple[np.ndarray, np.ndarray],
    iterations: int,
    steps: Steps,
) -> np.ndarray:
    """Run GrabCut up to ``iterations`` times from ``labels`` and ``models`` (both updated).

    It stops early once an iteration flips at most ``CONVERGED`` of the pixels, still
    stepping ``steps`` for the iterations left so the bar fills up.

    Parameters
    ----------
    work : Work
    labels : (h, w) uint8 ndarray
        GrabCut label codes; updated in place.
    models : (bgd, fgd) tuple of (1, 65) float64 ndarray
        GrabCut's colour models; updated in place.
    iterations : int
    steps : Steps
        Stepped once per iteration.

    Returns
    -------
    (h, w) uint8 ndarray
        ``labels``.
    """
    for done in range(iterations):
        before = labels & 1
        cv2.grabCut(work.pixels, labels, None, *models, 1, cv2.GC_EVAL)
        steps.step()
        if np.count_nonzero(before != (labels & 1)) <= CONVERGED * labels.size:
            for _ in range(iterations - done - 1):  # converged: the bar still fills up
                steps.step()
            break
    return labels


def fit_models(work: Work, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """GrabCut's colour models fitted (k-means) to the current labels.

    Parameters
    ----------
    work : Work
    labels : (h, w) uint8 ndarray
        GrabCut label codes.

    Returns
    -------
    (bgd, fgd) tuple of (1, 65) float64 ndarray

    Raises
    ------
    MaskError
        Fewer than ``MIN_SAMPLES`` foreground or background pixels.
    """
    _check_samples(labels)
    models = (np.zeros((1, 65)), np.zeros((1, 65)))
    cv2.grabCut(work.pixels, labels, None, *models, 0, cv2.GC_INIT_WITH_MASK)
    return models


def refine_labels(
    state: CutState, new: Sequence[Stroke], iterations: int, steps: Steps
) -> tuple[Work, np.ndarray]:
    """A refine: the new strokes painted into the stored labels and GrabCut iterated again.

    The colour models are refitted to the painted labels and GrabCut runs on the stored
    working image; the labels change only within ``REFINE_REACH`` of the new strokes
    (``near_strokes``), so a stroke corrects where it is drawn and every earlier
    correction stays as it was.

    Parameters
    ----------
    state : CutState
    new : sequence of Stroke
        The strokes not yet in ``state.labels``.
    iterations : int
    steps : Steps

    Returns
    -------
    work : Work
        ``state.work``.
    labels : (h, w) uint8 ndarray
        The new label map (``state.labels`` is not changed).

    Raises
    ------
    MaskError
        As ``fit_models``.
    """
    work = state.work
    labels = work.paint(state.labels, new)
    refined = iterate(work, labels.copy(), fit_models(work, labels), iterations, steps)
    near = near_strokes(work, new, work.box(state.rect))
    return work, np.where(near, refined, labels).astype(np.uint8)


def near_strokes(work: Work, strokes: Sequence[Stroke], box: Box) -> np.ndarray:
    """Working pixels within ``REFINE_REACH`` of the box's longer side from the strokes.

    Parameters
    ----------
    work : Work
    strokes : sequence of Stroke
    box : (x0, y0, x1, y1) tuple of int
        The rectangle in working pixels (``Work.box``).

    Returns
    -------
    (h, w) bool ndarray
        All True when no stroke touches the working grid.
    """
    footprint = work.footprint(strokes)
    if not footprint.any():
        return np.ones(footprint.shape, bool)
    reach = REFINE_REACH * max(box[2] - box[0], box[3] - box[1])
    distance = cv2.distanceTransform((~footprint).astype(np.uint8), cv2.DIST_L2, 3)
    return distance <= reach


def clean_labels(labels: np.ndarray) -> np.ndarray:
    """Clean the foreground; write the change back into ``labels`` (probable codes only).

    Parameters
    ----------
    labels : (h, w) uint8 ndarray
        GrabCut label codes; changed in place (a dropped piece becomes ``GC_PR_BGD``, a
        filled hole ``GC_PR_FGD``).

    Returns
    -------
    (h, w) bool ndarray
        The cleaned foreground (``cleanup.clean_mask`` with the sure labels as strokes).
    """
    fg = (labels & 1).astype(bool)
    cleaned = clean_mask(fg, sure_fg=labels == cv2.GC_FGD, sure_bg=labels == cv2.GC_BGD)
    labels[fg & ~cleaned & (labels == cv2.GC_PR_FGD)] = cv2.GC_PR_BGD
    labels[cleaned & ~fg & (labels == cv2.GC_PR_BGD)] = cv2.GC_PR_FGD
    return cleaned


def to_photo(image: np.ndarray, state: CutState, fg: np.ndarray) -> CutResult:
    """The cleaned working mask at the photo's resolution, with sure strokes on top.

    Parameters
    ----------
    image : (H, W, 3) or (H, W, 4) uint8 ndarray
        The photo.
    state : CutState
    fg : (h, w) bool ndarray
        The working foreground.

    Returns
    -------
    CutResult
        Nothing outside ``state.rect``; empty, with bbox (rect x, rect y, 0, 0), when
        ``fg`` is.
    """
    fg_box = mask_to_bbox(fg)
    if fg_box is None:
        return CutResult(np.zeros((0, 0), bool), (state.rect[0], state.rect[1], 0, 0), state)
    x, y, w, h = fg_box
    region = cut_edges.refine_region((x, y, x + w, y + h), state.crop, state.scale_xy)
    full = cut_edges.full_resolution_mask(image, fg, state.crop, state.scale_xy, region)
    rx, ry, rw, rh = state.rect  # GrabCut keeps nothing outside the rectangle
    x0, y0 = max(rx, region[0]), max(ry, region[1])
    x1, y1 = min(rx + rw, region[2]), min(ry + rh, region[3])
    full = full[y0 - region[1] : y1 - region[1], x0 - region[0] : x1 - region[0]]
    sure = [s for s in state.strokes if s.is_sure]
    if sure:
        full = paint_strokes(full, sure, offset=(x0, y0))
    mask, bbox = crop_to_mask(full, offset=(x0, y0))
    return CutResult(mask, bbox, state)


def finish_cut(start: CutStart, work: Work, labels: np.ndarray) -> CutResult:
    """The cleaned final labels as a photo-resolution ``CutResult`` (the last progress step).

    Parameters
    ----------
    start : CutStart
    work : Work
    labels : (h, w) uint8 ndarray
        The final GrabCut labels; cleaned in place (``clean_labels``) and kept, made
        read-only, in the result's state.

    Returns
    -------
    CutResult
    """
    fg = clean_labels(labels)
    shape = start.image.shape[:2]
    state = CutState(
        shape, start.rect, work.crop, work.scale_xy, work.pixels, labels, start.strokes
    )
    result = to_photo(start.image, state, fg)
    start.steps.step()
    return result

"""Cutting an animal out of a photo: GrabCut from a rectangle and strokes, fast on any size.

``grabcut(image, rect, strokes=..., previous=...)`` is the one entry point (the cut panel
calls it from a worker thread, ``herdstudio cut`` from the command line):

1. **Crop and reduce.** GrabCut works on the rectangle grown by ``MARGIN_FRACTION`` per
   side (at least ``MARGIN_MIN`` px), reduced so that its longer side is at most
   ``max_side`` pixels. Its cost no longer depends on the photo's size.
2. **Initialise** (``cut_init``): a probable-background band inside the rectangle, the
   most background-like inside pixels as probable background, a smoothed Lab working
   image; then the strokes, painted at the working resolution.
3. **Iterate** GrabCut ``iterations`` times, one at a time, calling ``progress`` between
   them (it may raise ``Cancelled``, which propagates). If nothing is found, or (without
   strokes) the cut spans too little of the rectangle to be the boxed animal
   (``PLAUSIBLE_SPAN``), one retry seeds a sure-foreground core at the rectangle's centre.
4. **Clean** (``mask_cleanup``): stray pieces and pinholes go, written back into the label
   map so a refine starts from what the user sees.
5. **Back to full resolution** (``cut_edges``): bilinear upsampling, and within a working
   pixel of the boundary a guided filter on the photo's luminance; sure strokes are then
   painted at full resolution.

A refine passes the last ``CutResult`` as ``previous`` and *all* strokes of the cut so far:
the strokes the previous result already holds are recognised (by value) and only the new
ones are painted into its label map; the colour models are refitted to that map
(``GC_INIT_WITH_MASK``, as in OpenCV's grabcut sample) and GrabCut iterates again on the
stored working image, so a refine skips the crop, the reduction and the initialisation.
When ``previous`` does not fit (other photo or rectangle, strokes removed, a foreground
stroke outside the rectangle) the cut starts afresh with all the strokes. GrabCut's k-means
start is seeded (``rng``), so the same input gives the same mask. The steps shared with
``herd.herd_cut`` are in three modules: the checks and the start in ``grabcut_request``,
the working image and the cut's state in ``grabcut_work``, the colour models, iterations,
refine and the way back to the photo in ``grabcut_steps``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from herdstudio.core.cut import initial as cut_init
from herdstudio.core.cut.cleanup import clean_mask, mask_to_bbox
from herdstudio.core.cut.grabcut_request import crop_box, start_cut
from herdstudio.core.cut.grabcut_steps import (
    RETRY_ITERATIONS,
    finish_cut,
    fit_models,
    iterate,
    refine_labels,
)
from herdstudio.core.cut.grabcut_work import DEFAULT_MAX_SIDE, Box, CutResult, CutState, Steps, Work
from herdstudio.core.cut.strokes import (
    LABEL_CODES,
    Stroke,
    paint_labels,
    paint_strokes,
    polygon_mask,
)
from herdstudio.core.project.model import Progress, RngLike

__all__ = [
    "DEFAULT_MAX_SIDE",
    "LABEL_CODES",
    "CutResult",
    "CutState",
    "Stroke",
    "clean_mask",
    "grabcut",
    "mask_to_bbox",
    "paint_labels",
    "paint_strokes",
    "polygon_mask",
]

COLLAPSE_FRACTION = 0.1
"""A proposal covering less than this share of the rectangle counts as 'found nothing'."""
PLAUSIBLE_SPAN = 0.5
"""A rectangle-only cut whose bounding box covers less of the rectangle than this is
implausible for a box drawn around one animal (GrabCut took another object in the box,
e.g. a light sheep's back in a dark sheep's box): a cut seeded at the rectangle's centre
is tried too, and the one spanning more of the rectangle kept."""


def _initial_models(
    work: Work, labels: np.ndarray, free: np.ndarray
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """Move the background-like ``free`` pixels of a first labelling to probable
    background (see ``cut_init``) and fit the colour models to the result."""
    background = fit_models(work, labels)[0]
    labels = cut_init.mark_background_like(labels, work.pixels, background, free)
    return labels, fit_models(work, labels)


def _propose(
    image: np.ndarray,
    rect: Box,
    strokes: tuple[Stroke, ...],
    iterations: int,
    max_side: int,
    steps: Steps,
) -> tuple[Work, np.ndarray]:
    """A first cut from the rectangle (and strokes): the working image and final labels."""
    work = Work.of(image, crop_box(rect, image.shape[:2]), max_side)
    box = work.box(rect)
    start = work.paint(cut_init.rect_labels(work.pixels.shape[:2], box), strokes)
    free = ~work.footprint(strokes)
    labels, models = _initial_models(work, start.copy(), free)
    labels = iterate(work, labels, models, iterations, steps)
    area = (box[2] - box[0]) * (box[3] - box[1])
    found = np.count_nonzero(labels & 1)
    collapsed = found < COLLAPSE_FRACTION * area and not any(s.label == "fg" for s in strokes)
    if collapsed or (not strokes and _span(labels, box) < PLAUSIBLE_SPAN):
        again = min(iterations, RETRY_ITERATIONS)
        steps.total += again
        # seeded without the background-like marking, which is what misled the first cut
        other = work.paint(cut_init.core_labels(start, box), strokes)
        other = iterate(work, other, fit_models(work, other), again, steps)
        if collapsed or _span(other, box) > _span(labels, box):
            labels = other
    return work, labels


def _span(labels: np.ndarray, box: Box) -> float:
    """The share of ``box`` (x0, y0, x1, y1) covered by the foreground's bounding box."""
    x0, y0, x1, y1 = box
    found = mask_to_bbox(clean_mask((labels[y0:y1, x0:x1] & 1).astype(bool)))
    return 0.0 if found is None else found[2] * found[3] / ((x1 - x0) * (y1 - y0))


def grabcut(
    image: np.ndarray,
    rect: Sequence[float],
    *,
    strokes: Sequence[Stroke] = (),
    previous: CutResult | None = None,
    iterations: int = 5,
    max_side: int = DEFAULT_MAX_SIDE,
    progress: Progress | None = None,
    rng: RngLike = 0,
) -> CutResult:
    """Cut the animal in ``rect`` (x, y, w, h) out of ``image`` (uint8 RGB; alpha ignored).

    ``strokes`` are all hint strokes of this cut so far (labels as in OpenCV's grabcut
    sample); ``previous`` the last result of the same cut, to refine from (see the module
    docstring); ``max_side`` caps GrabCut's working resolution (a refine keeps the
    previous one). ``progress(done, total)`` is called after every iteration and may raise
    ``Cancelled``. ``rng`` seeds GrabCut's k-means start (default: the same every call).
    A rectangle partly outside the photo is clipped. Raises ``ImageError`` for an unusable
    photo and ``MaskError`` for an empty, tiny or outside rectangle, or strokes that leave
    GrabCut nothing to separate.

    Parameters
    ----------
    image : (H, W, 3) or (H, W, 4) uint8 ndarray
        The photo, RGB (an alpha channel is ignored).
    rect : (x, y, w, h) sequence of float
        The box around the animal in photo pixels, x right and y down from the top-left.
    strokes : sequence of Stroke
        Every hint stroke of this cut so far, ``points_xy`` (N, 2) in photo pixels.
    previous : CutResult, optional
        The last result of the same cut, to refine from.
    iterations : int
        GrabCut iterations.
    max_side : int
        The longer side of GrabCut's working image, in pixels.
    progress : callable ``(done, total) -> None``, optional
        Called after every iteration; may raise ``Cancelled``.
    rng : numpy.random.Generator, int or None
        Seeds GrabCut's k-means start.

    Returns
    -------
    CutResult
        ``mask`` bool (h, w) covering ``bbox`` (x, y, w, h) in photo pixels, and the state
        a later refinement continues from.

    Raises
    ------
    ImageError
        An unusable photo.
    MaskError
        An empty, tiny or outside rectangle, or strokes that leave nothing to separate.
    Cancelled
        When ``progress`` cancels.
    """
    start = start_cut(image, rect, strokes, previous, iterations, max_side, progress, rng)
    if start.new is None:
        work, labels = _propose(
            start.image, start.rect, start.strokes, iterations, max_side, start.steps
        )
    else:
        work, labels = refine_labels(previous.state, start.new, iterations, start.steps)
    return finish_cut(start, work, labels)

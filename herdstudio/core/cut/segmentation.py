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
start is seeded (``rng``), so the same input gives the same mask.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from herdstudio.core.cut import edges as cut_edges
from herdstudio.core.cut import initial as cut_init
from herdstudio.core.cut.cleanup import clean_mask, crop_to_mask, mask_to_bbox
from herdstudio.core.cut.strokes import (
    LABEL_CODES,
    Stroke,
    paint_labels,
    paint_strokes,
    polygon_mask,
    stroke_footprint,
)
from herdstudio.core.errors import ImageError, MaskError
from herdstudio.core.project.model import Progress, RngLike, as_rng

__all__ = [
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

DEFAULT_MAX_SIDE = 300
"""Longest side of GrabCut's working image (at most ~100 000 pixels: see the benchmark)."""
MARGIN_FRACTION = 0.1
MARGIN_MIN = 8
MIN_RECT_SIDE = 4
MIN_WORK_SIDE = 32
COLLAPSE_FRACTION = 0.1
"""A proposal covering less than this share of the rectangle counts as 'found nothing'."""
PLAUSIBLE_SPAN = 0.5
"""A rectangle-only cut whose bounding box covers less of the rectangle than this is
implausible for a box drawn around one animal (GrabCut took another object in the box,
e.g. a light sheep's back in a dark sheep's box): a cut seeded at the rectangle's centre
is tried too, and the one spanning more of the rectangle kept."""
_MIN_SAMPLES = 10
CONVERGED = 0.001
"""GrabCut stops iterating early once an iteration flips at most this share of the crop's
pixels (the rest would change next to nothing and cost ~0.1 s each on a 300 px crop)."""

Box = tuple[int, int, int, int]


@dataclass(frozen=True, eq=False)
class CutState:
    """What a refine starts from; treat as opaque outside this module.

    ``image_shape`` (H, W) is the photo's; ``rect`` (x, y, w, h) the rectangle as used
    (clipped to the photo, grown over foreground strokes); ``crop`` (x0, y0, x1, y1) the
    photo box GrabCut works on; ``scale_xy`` its working pixels per photo pixel;
    ``pixels`` the crop's working image (uint8 Lab, shared by every refine of a cut);
    ``labels`` its uint8 GrabCut label map (``cv2.GC_BGD`` ... ``GC_PR_FGD``, after
    clean-up); ``strokes`` every stroke painted into ``labels``, in order. Arrays are
    read-only. About 4 bytes per working pixel (under 0.4 MB) plus the shared image.
    """

    image_shape: tuple[int, int]
    rect: Box
    crop: Box
    scale_xy: tuple[float, float]
    pixels: np.ndarray
    labels: np.ndarray
    strokes: tuple[Stroke, ...]

    def __post_init__(self) -> None:
        for array in (self.pixels, self.labels):
            array.flags.writeable = False

    @property
    def work(self) -> _Work:
        return _Work(self.crop, self.scale_xy, self.pixels)


@dataclass(frozen=True, eq=False)
class CutResult:
    """A cut: ``mask`` (bool, covering ``bbox`` = (x, y, w, h) in the photo) and ``state``.

    An empty cut has a (0, 0) mask and a zero-size bbox; ``state`` is kept so that strokes
    can still refine it.
    """

    mask: np.ndarray
    bbox: Box
    state: CutState

    @property
    def is_empty(self) -> bool:
        """True when GrabCut kept nothing."""
        return self.mask.size == 0

    def full_mask(self) -> np.ndarray:
        """The mask on a photo-sized canvas (for saving or display)."""
        height, width = self.state.image_shape
        out = np.zeros((height, width), bool)
        x, y, w, h = self.bbox
        out[y : y + h, x : x + w] = self.mask
        return out


def _check_image(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] not in (3, 4):
        raise ImageError(
            f"GrabCut needs an 8-bit RGB or RGBA photo, got {image.dtype} of shape {image.shape}"
        )
    if min(image.shape[:2]) < MIN_RECT_SIDE:
        raise ImageError(f"the photo ({image.shape[1]}x{image.shape[0]}) is too small to cut")
    return np.ascontiguousarray(image)  # OpenCV refuses flipped or strided views


def _show(rect: Sequence[float]) -> str:
    """``x,y,w,h`` as the user typed it (integers without a decimal point)."""
    return ",".join(f"{float(v):g}" for v in rect)


def _check_rect(rect: Sequence[float], shape: tuple[int, int]) -> Box:
    """The rectangle as ints, clipped to the photo; MaskError when unusable."""
    try:
        x, y, w, h = (float(v) for v in rect)
    except (TypeError, ValueError):
        raise MaskError(f"a rectangle is four numbers x, y, w, h; got {rect!r}") from None
    if not all(math.isfinite(v) for v in (x, y, w, h)) or w <= 0 or h <= 0:
        raise MaskError(f"the rectangle {_show(rect)} is empty: drag a box around the animal")
    height, width = shape
    x0, y0 = max(0, math.floor(x)), max(0, math.floor(y))
    x1, y1 = min(width, math.ceil(x + w)), min(height, math.ceil(y + h))
    if x1 <= x0 or y1 <= y0:
        raise MaskError(f"the rectangle {_show(rect)} lies outside the {width}x{height} photo")
    if min(x1 - x0, y1 - y0) < MIN_RECT_SIDE:
        raise MaskError(
            f"the rectangle {_show(rect)} is too small (under {MIN_RECT_SIDE} px inside the "
            "photo): drag a box around the whole animal"
        )
    return x0, y0, x1 - x0, y1 - y0


def _grow_over_strokes(rect: Box, strokes: Sequence[Stroke], shape: tuple[int, int]) -> Box:
    """The rectangle grown to hold every foreground stroke (clipped to the photo)."""
    x0, y0, x1, y1 = rect[0], rect[1], rect[0] + rect[2], rect[1] + rect[3]
    for stroke in strokes:
        if stroke.adds:
            sx0, sy0, sx1, sy1 = stroke.extent()
            x0, y0 = min(x0, math.floor(sx0)), min(y0, math.floor(sy0))
            x1, y1 = max(x1, math.ceil(sx1)), max(y1, math.ceil(sy1))
    height, width = shape
    x0, y0, x1, y1 = max(0, x0), max(0, y0), min(width, x1), min(height, y1)
    return x0, y0, x1 - x0, y1 - y0


def _crop_box(rect: Box, shape: tuple[int, int]) -> Box:
    x, y, w, h = rect
    mx = max(MARGIN_MIN, round(MARGIN_FRACTION * w))
    my = max(MARGIN_MIN, round(MARGIN_FRACTION * h))
    height, width = shape
    return max(0, x - mx), max(0, y - my), min(width, x + w + mx), min(height, y + h + my)


def _seed(rng: RngLike) -> None:
    """Seed OpenCV's (per-thread) RNG, which GrabCut's k-means start draws from."""
    cv2.setRNGSeed(int(as_rng(rng).integers(0, 2**31 - 1)))


@dataclass(frozen=True, eq=False)
class _Work:
    """A crop's working image and the photo <-> working-pixel mapping."""

    crop: Box
    scale_xy: tuple[float, float]
    pixels: np.ndarray

    @classmethod
    def of(cls, image: np.ndarray, crop: Box, max_side: int) -> _Work:
        """The crop of ``image`` reduced to at most ``max_side`` pixels a side."""
        cx0, cy0, cx1, cy1 = crop
        width, height = cx1 - cx0, cy1 - cy0
        scale = min(1.0, max_side / max(width, height))
        size = (  # a thin crop keeps a few rows (its pixels are then not square)
            max(round(width * scale), min(width, MIN_WORK_SIDE)),
            max(round(height * scale), min(height, MIN_WORK_SIDE)),
        )
        scale_xy = (size[0] / width, size[1] / height)
        return cls(crop, scale_xy, cut_init.working_image(image[cy0:cy1, cx0:cx1], size))

    @property
    def offset(self) -> tuple[float, float]:
        return float(self.crop[0]), float(self.crop[1])

    def box(self, rect: Box) -> Box:
        """``rect`` (x, y, w, h) in working pixels (x0, y0, x1, y1), at least 1 px each way."""
        (sx, sy), (cx0, cy0) = self.scale_xy, self.offset
        x, y, w, h = rect
        x0, y0 = math.floor((x - cx0) * sx), math.floor((y - cy0) * sy)
        x1 = max(x0 + 1, math.ceil((x + w - cx0) * sx))
        y1 = max(y0 + 1, math.ceil((y + h - cy0) * sy))
        return x0, y0, x1, y1

    def paint(self, labels: np.ndarray, strokes: Sequence[Stroke]) -> np.ndarray:
        return paint_labels(labels, strokes, offset=self.offset, scale=self.scale_xy)

    def footprint(self, strokes: Sequence[Stroke]) -> np.ndarray:
        return stroke_footprint(
            self.pixels.shape[:2], strokes, offset=self.offset, scale=self.scale_xy
        )


class _Steps:
    """Progress over GrabCut's iterations (plus one step for the full-resolution mask)."""

    def __init__(self, iterations: int, progress: Progress | None) -> None:
        self.done, self.total, self.progress = 0, iterations + 1, progress

    def step(self) -> None:
        self.done += 1
        if self.progress is not None:
            self.progress(self.done, self.total)


def _check_samples(labels: np.ndarray) -> None:
    """GrabCut's k-means needs a few pixels on each side; say what to do when not."""
    foreground = int(np.count_nonzero(labels & 1))
    if foreground < _MIN_SAMPLES:
        raise MaskError(
            "nothing inside the rectangle can be foreground: "
            "remove some background strokes or draw a larger rectangle"
        )
    if labels.size - foreground < _MIN_SAMPLES:
        raise MaskError(
            "nothing is left as background: "
            "leave room around the animal or remove some foreground strokes"
        )


def _iterate(
    work: _Work,
    labels: np.ndarray,
    models: tuple[np.ndarray, np.ndarray],
    iterations: int,
    steps: _Steps,
) -> np.ndarray:
    """Run GrabCut up to ``iterations`` times from ``labels`` and ``models`` (both updated),
    fewer once it has converged (``CONVERGED``)."""
    for done in range(iterations):
        before = labels & 1
        cv2.grabCut(work.pixels, labels, None, *models, 1, cv2.GC_EVAL)
        steps.step()
        if np.count_nonzero(before != (labels & 1)) <= CONVERGED * labels.size:
            for _ in range(iterations - done - 1):  # converged: the bar still fills up
                steps.step()
            break
    return labels


def _fit_models(work: _Work, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """GrabCut's colour models fitted (k-means) to the current labels."""
    _check_samples(labels)
    models = (np.zeros((1, 65)), np.zeros((1, 65)))
    cv2.grabCut(work.pixels, labels, None, *models, 0, cv2.GC_INIT_WITH_MASK)
    return models


def _initial_models(
    work: _Work, labels: np.ndarray, free: np.ndarray
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """Move the background-like ``free`` pixels of a first labelling to probable
    background (see ``cut_init``) and fit the colour models to the result."""
    background = _fit_models(work, labels)[0]
    labels = cut_init.mark_background_like(labels, work.pixels, background, free)
    return labels, _fit_models(work, labels)


def _propose(
    image: np.ndarray,
    rect: Box,
    strokes: tuple[Stroke, ...],
    iterations: int,
    max_side: int,
    steps: _Steps,
) -> tuple[_Work, np.ndarray]:
    """A first cut from the rectangle (and strokes): the working image and final labels."""
    work = _Work.of(image, _crop_box(rect, image.shape[:2]), max_side)
    box = work.box(rect)
    start = work.paint(cut_init.rect_labels(work.pixels.shape[:2], box), strokes)
    free = ~work.footprint(strokes)
    labels, models = _initial_models(work, start.copy(), free)
    labels = _iterate(work, labels, models, iterations, steps)
    area = (box[2] - box[0]) * (box[3] - box[1])
    found = np.count_nonzero(labels & 1)
    collapsed = found < COLLAPSE_FRACTION * area and not any(s.label == "fg" for s in strokes)
    if collapsed or (not strokes and _span(labels, box) < PLAUSIBLE_SPAN):
        steps.total += iterations
        # seeded without the background-like marking, which is what misled the first cut
        other = work.paint(cut_init.core_labels(start, box), strokes)
        other = _iterate(work, other, _fit_models(work, other), iterations, steps)
        if collapsed or _span(other, box) > _span(labels, box):
            labels = other
    return work, labels


def refine_labels(
    state: CutState, new: Sequence[Stroke], iterations: int, steps: _Steps
) -> tuple[_Work, np.ndarray]:
    """A refine: ``new`` strokes painted into the stored label map, the colour models
    refitted to it and GrabCut iterated again on the stored working image."""
    work = state.work
    labels = work.paint(state.labels, new)
    return work, _iterate(work, labels, _fit_models(work, labels), iterations, steps)


def _span(labels: np.ndarray, box: Box) -> float:
    """The share of ``box`` (x0, y0, x1, y1) covered by the foreground's bounding box."""
    x0, y0, x1, y1 = box
    found = mask_to_bbox(clean_mask((labels[y0:y1, x0:x1] & 1).astype(bool)))
    return 0.0 if found is None else found[2] * found[3] / ((x1 - x0) * (y1 - y0))


def _clean(labels: np.ndarray) -> np.ndarray:
    """Clean the foreground; write the change back into ``labels`` (probable codes only)."""
    fg = (labels & 1).astype(bool)
    cleaned = clean_mask(fg, sure_fg=labels == cv2.GC_FGD, sure_bg=labels == cv2.GC_BGD)
    labels[fg & ~cleaned & (labels == cv2.GC_PR_FGD)] = cv2.GC_PR_BGD
    labels[cleaned & ~fg & (labels == cv2.GC_PR_BGD)] = cv2.GC_PR_FGD
    return cleaned


def _to_photo(image: np.ndarray, state: CutState, fg: np.ndarray) -> CutResult:
    """The cleaned working mask at the photo's resolution, with sure strokes on top."""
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


def _new_strokes(
    state: CutState, shape: tuple[int, int], rect: Box, strokes: tuple[Stroke, ...]
) -> tuple[Stroke, ...] | None:
    """The strokes to add to ``state``, or None when it cannot be refined with them."""
    old = state.strokes
    if state.image_shape != shape or state.rect != rect or len(strokes) < len(old):
        return None
    if not all(a.same_as(b) for a, b in zip(old, strokes, strict=False)):
        return None
    return strokes[len(old) :]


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
    image = _check_image(image)
    if iterations < 1 or max_side < 16:
        raise ValueError(f"need iterations >= 1 and max_side >= 16, got {iterations}, {max_side}")
    shape = image.shape[:2]
    strokes = tuple(strokes)
    if not all(isinstance(s, Stroke) for s in strokes):
        raise MaskError("strokes must be segmentation.Stroke values")
    rect = _grow_over_strokes(_check_rect(rect, shape), strokes, shape)
    _seed(rng)
    steps = _Steps(iterations, progress)
    new = None if previous is None else _new_strokes(previous.state, shape, rect, strokes)
    if new is None:
        work, labels = _propose(image, rect, strokes, iterations, max_side, steps)
    else:
        work, labels = refine_labels(previous.state, new, iterations, steps)
    fg = _clean(labels)
    state = CutState(shape, rect, work.crop, work.scale_xy, work.pixels, labels, strokes)
    result = _to_photo(image, state, fg)
    steps.step()
    return result

"""The steps a GrabCut cut is made of, shared by ``segmentation.grabcut`` and ``herd.herd_cut``.

Checking the photo, the rectangle and the strokes; the crop and its reduced working image
(``Work``); GrabCut's colour models and iterations; the refine of a stored label map; and
the way back to a photo-resolution ``CutResult``. ``start_cut`` and ``finish_cut`` are the
common beginning and end of both cuts, so what differs between them is only how the first
label map is made (see the two modules' docstrings).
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
from herdstudio.core.cut.strokes import Stroke, paint_labels, paint_strokes, stroke_footprint
from herdstudio.core.errors import ImageError, MaskError
from herdstudio.core.project.model import Progress, RngLike, as_rng

DEFAULT_MAX_SIDE = 300
"""Longest side of GrabCut's working image (at most ~100 000 pixels: see the benchmark)."""
MARGIN_FRACTION = 0.1
MARGIN_MIN = 8
MIN_RECT_SIDE = 4
MIN_WORK_SIDE = 32
MIN_SAMPLES = 10
CONVERGED = 0.001
"""GrabCut stops iterating early once an iteration flips at most this share of the crop's
pixels (the rest would change next to nothing and cost ~0.1 s each on a 300 px crop)."""

RETRY_ITERATIONS = 3
"""GrabCut iterations of a second try within one cut (the plausibility retry seeded at
the box's centre, the herd cut's reruns): each starts near an answer."""

REFINE_REACH = 0.25
"""A refine changes labels only this far (share of the box's longer side) from its strokes."""

Box = tuple[int, int, int, int]


@dataclass(frozen=True, eq=False)
class CutState:
    """What a refine starts from; treat as opaque outside this module.

    Arrays are read-only. About 4 bytes per working pixel (under 0.4 MB) plus the shared
    image.

    Attributes
    ----------
    image_shape : (H, W) tuple of int
        The photo's.
    rect : (x, y, w, h) tuple of int
        The rectangle as used (clipped to the photo, grown over foreground strokes).
    crop : (x0, y0, x1, y1) tuple of int
        The photo box GrabCut works on.
    scale_xy : (sx, sy) tuple of float
        Working pixels per photo pixel.
    pixels : (h, w, 3) uint8 ndarray
        The crop's working image, CIE Lab (shared by every refine of a cut).
    labels : (h, w) uint8 ndarray
        Its GrabCut label map (``cv2.GC_BGD`` ... ``GC_PR_FGD``, after clean-up).
    strokes : tuple of Stroke
        Every stroke painted into ``labels``, in order.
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
    def work(self) -> Work:
        return Work(self.crop, self.scale_xy, self.pixels)


@dataclass(frozen=True, eq=False)
class CutResult:
    """A cut: the mask in its photo box, and the state a refine continues from.

    Attributes
    ----------
    mask : (h, w) bool ndarray
        (0, 0) for an empty cut.
    bbox : (x, y, w, h) tuple of int
        Where ``mask`` sits in the photo; zero-size for an empty cut.
    state : CutState
        Kept for an empty cut too, so that strokes can still refine it.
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


def check_image(image: np.ndarray) -> np.ndarray:
    """The photo as a contiguous array, checked to be something GrabCut can cut.

    Parameters
    ----------
    image : (H, W, 3) or (H, W, 4) uint8 ndarray

    Returns
    -------
    (H, W, 3) or (H, W, 4) uint8 ndarray
        ``image`` itself when already C-contiguous, else a contiguous copy.

    Raises
    ------
    ImageError
        Not 8-bit RGB or RGBA, or a side under ``MIN_RECT_SIDE`` pixels.
    """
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


def check_rect(rect: Sequence[float], shape: tuple[int, int]) -> Box:
    """The rectangle as ints, rounded outwards and clipped to the photo.

    Parameters
    ----------
    rect : (x, y, w, h) sequence of float
        Photo pixels.
    shape : (H, W) tuple of int
        The photo's.

    Returns
    -------
    (x, y, w, h) tuple of int

    Raises
    ------
    MaskError
        Not four numbers, not finite, empty, outside the photo, or under
        ``MIN_RECT_SIDE`` pixels a side inside it.
    """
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


def grow_over_strokes(rect: Box, strokes: Sequence[Stroke], shape: tuple[int, int]) -> Box:
    """The rectangle grown to hold every foreground stroke (clipped to the photo).

    Parameters
    ----------
    rect : (x, y, w, h) tuple of int
    strokes : sequence of Stroke
        Only those that add (``Stroke.adds``) count.
    shape : (H, W) tuple of int
        The photo's.

    Returns
    -------
    (x, y, w, h) tuple of int
    """
    x0, y0, x1, y1 = rect[0], rect[1], rect[0] + rect[2], rect[1] + rect[3]
    for stroke in strokes:
        if stroke.adds:
            sx0, sy0, sx1, sy1 = stroke.extent()
            x0, y0 = min(x0, math.floor(sx0)), min(y0, math.floor(sy0))
            x1, y1 = max(x1, math.ceil(sx1)), max(y1, math.ceil(sy1))
    height, width = shape
    x0, y0, x1, y1 = max(0, x0), max(0, y0), min(width, x1), min(height, y1)
    return x0, y0, x1 - x0, y1 - y0


def crop_box(rect: Box, shape: tuple[int, int]) -> Box:
    """The photo box GrabCut works on: ``rect`` with a margin for the background model.

    Parameters
    ----------
    rect : (x, y, w, h) tuple of int
    shape : (H, W) tuple of int
        The photo's; the box is clipped to it.

    Returns
    -------
    (x0, y0, x1, y1) tuple of int
        ``rect`` grown by ``MARGIN_FRACTION`` of its size per side, at least ``MARGIN_MIN``
        pixels.
    """
    x, y, w, h = rect
    mx = max(MARGIN_MIN, round(MARGIN_FRACTION * w))
    my = max(MARGIN_MIN, round(MARGIN_FRACTION * h))
    height, width = shape
    return max(0, x - mx), max(0, y - my), min(width, x + w + mx), min(height, y + h + my)


def seed_opencv(rng: RngLike) -> None:
    """Seed OpenCV's (per-thread) RNG, which GrabCut's k-means start draws from.

    Parameters
    ----------
    rng : numpy.random.Generator, int or None
        One integer is drawn from it.
    """
    cv2.setRNGSeed(int(as_rng(rng).integers(0, 2**31 - 1)))


@dataclass(frozen=True, eq=False)
class Work:
    """A crop's working image and the photo <-> working-pixel mapping.

    Attributes
    ----------
    crop : (x0, y0, x1, y1) tuple of int
        The photo box.
    scale_xy : (sx, sy) tuple of float
        Working pixels per photo pixel (not equal: rounding, and a thin crop keeps at
        least ``MIN_WORK_SIDE`` rows or columns).
    pixels : (h, w, 3) uint8 ndarray
        The working image, CIE Lab (``initial.working_image``).
    """

    crop: Box
    scale_xy: tuple[float, float]
    pixels: np.ndarray

    @classmethod
    def of(cls, image: np.ndarray, crop: Box, max_side: int) -> Work:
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

    def on_grid(self, pieces: Sequence[tuple[np.ndarray, Box]]) -> np.ndarray:
        """Pixels of ``pieces`` ((h, w) bool mask, its bbox (x, y, w, h)) on the working
        grid: a byte canvas of the crop reduced by ``initial.shrink`` (no photo-sized
        canvas; on 24 MP a sample of the crop, not every pixel, is averaged).

        Returns
        -------
        (H', W') bool ndarray
            True where the pieces cover more than half of a working pixel.
        """
        cx0, cy0, cx1, cy1 = self.crop
        canvas = np.zeros((cy1 - cy0, cx1 - cx0), np.uint8)
        for mask, (x, y, w, h) in pieces:
            x0, y0, x1, y1 = max(x, cx0), max(y, cy0), min(x + w, cx1), min(y + h, cy1)
            if x1 > x0 and y1 > y0:
                part = canvas[y0 - cy0 : y1 - cy0, x0 - cx0 : x1 - cx0]
                part[mask[y0 - y : y1 - y, x0 - x : x1 - x]] = 255
        size = (self.pixels.shape[1], self.pixels.shape[0])
        return cut_init.shrink(canvas, size) > 127

    def paint(self, labels: np.ndarray, strokes: Sequence[Stroke]) -> np.ndarray:
        return paint_labels(labels, strokes, offset=self.offset, scale=self.scale_xy)

    def footprint(self, strokes: Sequence[Stroke]) -> np.ndarray:
        return stroke_footprint(
            self.pixels.shape[:2], strokes, offset=self.offset, scale=self.scale_xy
        )


class Steps:
    """Progress over GrabCut's iterations (plus one step for the full-resolution mask).

    Parameters
    ----------
    iterations : int
        ``total`` is ``iterations + 1``.
    progress : callable ``(done, total) -> None``, optional
        Called on every ``step``; may raise ``Cancelled``.
    """

    def __init__(self, iterations: int, progress: Progress | None) -> None:
        self.done, self.total, self.progress = 0, iterations + 1, progress

    def step(self) -> None:
        self.done += 1
        if self.progress is not None:
            self.progress(self.done, self.total)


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


def new_strokes(
    state: CutState, shape: tuple[int, int], rect: Box, strokes: tuple[Stroke, ...]
) -> tuple[Stroke, ...] | None:
    """The strokes to add to ``state``, or None when it cannot be refined with them.

    Parameters
    ----------
    state : CutState
    shape : (H, W) tuple of int
        The photo's.
    rect : (x, y, w, h) tuple of int
        The rectangle as used.
    strokes : tuple of Stroke
        Every stroke of the cut.

    Returns
    -------
    tuple of Stroke or None
        The strokes after ``state.strokes`` (possibly none); None when the photo shape or
        the rectangle differ or ``strokes`` does not start with ``state.strokes``.
    """
    old = state.strokes
    if state.image_shape != shape or state.rect != rect or len(strokes) < len(old):
        return None
    if not all(a.same_as(b) for a, b in zip(old, strokes, strict=False)):
        return None
    return strokes[len(old) :]


@dataclass(frozen=True, eq=False)
class CutStart:
    """A checked cut request.

    Attributes
    ----------
    image : (H, W, 3) or (H, W, 4) uint8 ndarray
    rect : (x, y, w, h) tuple of int
        The rectangle as used.
    strokes : tuple of Stroke
        All of them.
    new : tuple of Stroke or None
        The strokes to refine ``previous`` with; None: cut afresh.
    steps : Steps
    """

    image: np.ndarray
    rect: Box
    strokes: tuple[Stroke, ...]
    new: tuple[Stroke, ...] | None
    steps: Steps


def start_cut(
    image: np.ndarray,
    rect: Sequence[float],
    strokes: Sequence[Stroke],
    previous: CutResult | None,
    iterations: int,
    max_side: int,
    progress: Progress | None,
    rng: RngLike,
) -> CutStart:
    """Check a cut's arguments, seed OpenCV's RNG, find whether ``previous`` can be refined.

    Parameters
    ----------
    image, rect, strokes, previous, iterations, max_side, progress, rng
        As for ``segmentation.grabcut``.

    Returns
    -------
    CutStart

    Raises
    ------
    ImageError, MaskError
        As ``check_image`` and ``check_rect``; ``MaskError`` also for a stroke that is not
        a ``Stroke``.
    ValueError
        ``iterations`` under 1 or ``max_side`` under 16.
    """
    image = check_image(image)
    if iterations < 1 or max_side < 16:
        raise ValueError(f"need iterations >= 1 and max_side >= 16, got {iterations}, {max_side}")
    shape = image.shape[:2]
    strokes = tuple(strokes)
    if not all(isinstance(s, Stroke) for s in strokes):
        raise MaskError("strokes must be segmentation.Stroke values")
    rect = grow_over_strokes(check_rect(rect, shape), strokes, shape)
    seed_opencv(rng)
    new = None if previous is None else new_strokes(previous.state, shape, rect, strokes)
    return CutStart(image, rect, strokes, new, Steps(iterations, progress))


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

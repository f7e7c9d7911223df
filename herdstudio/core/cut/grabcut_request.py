"""Checking and starting a GrabCut cut: the photo, the rectangle, the strokes, the seed.

``check_image`` and ``check_rect`` turn what a user gave into what GrabCut can cut (or a
typed error saying what to change), ``grow_over_strokes`` and ``crop_box`` fix the photo box
the cut works on, and ``start_cut`` does all of that for ``segmentation.grabcut`` and
``herd.herd_cut``, also finding which strokes a stored cut can be refined with
(``new_strokes``). Kept apart from ``grabcut_steps`` because checking a request is its
own concern: the joint cut checks its boxes the same way, then runs its own graph cut
instead of those steps.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from herdstudio.core.cut.grabcut_work import Box, CutResult, CutState, Steps
from herdstudio.core.cut.strokes import Stroke
from herdstudio.core.errors import ImageError, MaskError
from herdstudio.core.project.model import Progress, RngLike, as_rng

MARGIN_FRACTION = 0.1
MARGIN_MIN = 8
MIN_RECT_SIDE = 4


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

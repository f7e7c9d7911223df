"""The values a GrabCut cut carries: its working image, its state and its result.

``Work`` is a crop's reduced CIE Lab working image with the photo <-> working-pixel
mapping, ``CutState`` what a refine continues from, ``CutResult`` the mask in its photo
box, and ``Steps`` the progress over GrabCut's iterations. They are shared by every module
of a cut (``grabcut_request`` checks and starts one, ``grabcut_steps`` runs and finishes
it), so they live apart from the steps that make and use them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from herdstudio.core.cut import initial as cut_init
from herdstudio.core.cut.strokes import Stroke, paint_labels, stroke_footprint
from herdstudio.core.project.model import Progress

DEFAULT_MAX_SIDE = 300
"""Longest side of GrabCut's working image (at most ~100 000 pixels: see the benchmark)."""
MIN_WORK_SIDE = 32

Box = tuple[int, int, int, int]


@dataclass(frozen=True, eq=False)
class CutState:
    """What a refine starts from; treat as opaque outside the ``grabcut_*`` modules.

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

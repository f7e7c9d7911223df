"""The cut engine slot: what turns a photo, a box, strokes and the accepted animals into a cut.

``GrabCutEngine`` (the default) is ``herd.herd_cut``. ``SamEngine`` runs a Segment
Anything model the user has (SAM, MobileSAM and the like, exported to ONNX as an image
encoder and a prompt decoder by the common exporters) with onnxruntime, installed with
``pip install 'herdstudio[sam]'``; ``load_engine`` picks one by name. Both take the same
inputs and return a ``CutResult`` whose state a later refine (of either engine) continues
from. The SAM engine's accuracy on herds has not been measured in this project.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np

from herdstudio.core.cut import grabcut_request, grabcut_work
from herdstudio.core.cut.herd import HerdOptions, herd_cut
from herdstudio.core.cut.sam_model import SamModel
from herdstudio.core.cut.shape_prior import Member
from herdstudio.core.cut.strokes import Stroke, stroke_footprint
from herdstudio.core.errors import InputFileError
from herdstudio.core.project.model import Progress, RngLike

ENGINES = ("grabcut", "sam")
POINTS_PER_STROKE = 4
"""A stroke becomes at most this many point prompts, spread along it."""
SAM_MARGIN = 0.15
"""The photo crop SAM sees: the box grown by this share per side."""


class CutEngine(Protocol):
    """Cut the animal in ``rect``; the accepted ``members`` are never taken (strokes win)."""

    def cut(
        self,
        image: np.ndarray,
        rect: Sequence[float],
        *,
        members: Sequence[Member] = (),
        strokes: Sequence[Stroke] = (),
        previous: grabcut_work.CutResult | None = None,
        progress: Progress | None = None,
        rng: RngLike = 0,
    ) -> grabcut_work.CutResult: ...


class GrabCutEngine:
    """Herd-aware GrabCut (``herd.herd_cut``) with its defaults.

    Parameters
    ----------
    options : HerdOptions
        Passed to ``herd_cut``.
    iterations : int
        GrabCut iterations per cut, passed to ``herd_cut``.
    """

    def __init__(self, *, options: HerdOptions = HerdOptions(), iterations: int = 5) -> None:  # noqa: B008
        self.options, self.iterations = options, iterations

    def cut(self, image, rect, *, members=(), strokes=(), previous=None, progress=None, rng=0):
        return herd_cut(
            image,
            rect,
            members=members,
            strokes=strokes,
            previous=previous,
            options=self.options,
            iterations=self.iterations,
            progress=progress,
            rng=rng,
        )


def stroke_points(strokes: Sequence[Stroke]) -> tuple[np.ndarray, np.ndarray]:
    """Point prompts and their labels from strokes, at most ``POINTS_PER_STROKE`` per stroke.

    Parameters
    ----------
    strokes : sequence of Stroke

    Returns
    -------
    points : (N, 2) float64 ndarray
        Photo (x, y), spread evenly along each stroke's points (its ends included).
    labels : (N,) float32 ndarray
        1.0 for a stroke that adds (a foreground label), 0.0 for one that removes.
    """
    points, labels = [], []
    for stroke in strokes:
        path = np.asarray(stroke.points_xy, np.float64).reshape(-1, 2)
        picks = np.unique(np.linspace(0, len(path) - 1, min(len(path), POINTS_PER_STROKE)).round())
        for index in picks.astype(int):
            points.append(path[index])
            labels.append(1.0 if stroke.adds else 0.0)
    return np.array(points, np.float64).reshape(-1, 2), np.array(labels, np.float32)


class SamEngine:
    """A SAM-family ONNX model: the box and the strokes (as points) are its prompts.

    The image embedding of the last crop is kept (keyed by the image array's ``id`` and
    the crop), so a refine of the same array and crop only runs the decoder.

    Parameters
    ----------
    model : SamModel
        The loaded encoder and decoder.
    """

    def __init__(self, model: SamModel) -> None:
        self.model = model
        self._cache: tuple[np.ndarray, tuple[int, ...], np.ndarray] | None = None

    def _embedding(self, image: np.ndarray, crop: tuple[int, int, int, int]) -> np.ndarray:
        """The encoder's output for the crop, kept for the refines of the same crop.

        The cache holds the photo array itself and compares it by identity, so another
        photo can never be taken for it (an ``id`` may be reused once an array is freed).
        """
        cached = self._cache
        if cached is None or cached[0] is not image or cached[1] != crop:
            x0, y0, x1, y1 = crop
            self._cache = (image, crop, self.model.encode(image[y0:y1, x0:x1, :3]))
        return self._cache[2]

    def cut(self, image, rect, *, members=(), strokes=(), previous=None, progress=None, rng=0):
        # ``strokes`` are all of them: a refine is a new cut
        image = grabcut_request.check_image(image)
        shape = image.shape[:2]
        box = grabcut_request.grow_over_strokes(
            grabcut_request.check_rect(rect, shape), strokes, shape
        )
        x, y, w, h = box
        mx, my = round(SAM_MARGIN * w), round(SAM_MARGIN * h)
        crop = (
            max(0, x - mx),
            max(0, y - my),
            min(shape[1], x + w + mx),
            min(shape[0], y + h + my),
        )
        embedding = self._embedding(image, crop)
        if progress is not None:
            progress(1, 2)
        points, labels = stroke_points(strokes)
        offset = np.array(crop[:2], np.float64)
        corners = np.array([[x, y], [x + w, y + h]], np.float64)
        size = (crop[3] - crop[1], crop[2] - crop[0])
        logits = self.model.decode(embedding, size, corners - offset, points - offset, labels)
        mask = np.zeros(shape, bool)
        mask[crop[1] : crop[3], crop[0] : crop[2]] = logits > 0
        inside = np.zeros(shape, bool)
        inside[y : y + h, x : x + w] = True
        mask &= inside | stroke_footprint(shape, [s for s in strokes if s.adds])
        _apply_strokes(mask, strokes)
        _avoid(mask, members, strokes)
        if progress is not None:
            progress(2, 2)
        return _result(image, box, crop, mask, tuple(strokes))


def _apply_strokes(mask: np.ndarray, strokes: Sequence[Stroke]) -> None:
    """Sure strokes are obeyed exactly, as in a GrabCut cut."""
    for stroke in strokes:
        if stroke.label in ("fg", "bg"):
            mask[stroke_footprint(mask.shape, [stroke])] = stroke.label == "fg"


def _avoid(mask: np.ndarray, members: Sequence[Member], strokes: Sequence[Stroke]) -> None:
    """Accepted animals stay background, except under a foreground stroke."""
    sure = stroke_footprint(mask.shape, [s for s in strokes if s.adds])
    for member in members:
        mx, my, mw, mh = member.bbox
        part = mask[my : my + mh, mx : mx + mw]
        part &= ~(member.mask & ~sure[my : my + mh, mx : mx + mw])


def _result(image, box, crop, mask, strokes) -> grabcut_work.CutResult:
    """A ``CutResult`` whose state holds the SAM mask as GrabCut labels (for refines)."""
    from herdstudio.core.cut.cleanup import crop_to_mask

    work = grabcut_work.Work.of(image, crop, grabcut_work.DEFAULT_MAX_SIDE)
    h, w = work.pixels.shape[:2]
    x0, y0, x1, y1 = crop
    small = cv2.resize(mask[y0:y1, x0:x1].astype(np.uint8), (w, h), interpolation=cv2.INTER_NEAREST)
    labels = np.where(small > 0, cv2.GC_PR_FGD, cv2.GC_PR_BGD).astype(np.uint8)
    state = grabcut_work.CutState(
        image.shape[:2], box, crop, work.scale_xy, work.pixels, labels, strokes
    )
    cut, bbox = crop_to_mask(mask)
    return grabcut_work.CutResult(cut, bbox, state)


def load_engine(name: str, model: str | Path | None = None) -> CutEngine:
    """The engine ``name`` (one of ``ENGINES``); ``sam`` needs ``model``.

    Parameters
    ----------
    name : {"grabcut", "sam"}
    model : str or Path, optional
        The SAM model (see ``sam_model.SamModel.load``); must be None for ``grabcut``.

    Returns
    -------
    CutEngine

    Raises
    ------
    InputFileError
        An unknown name, a model given to GrabCut, no model for SAM, or a model
        ``SamModel.load`` cannot load; the message is one line.
    """
    if name == "grabcut":
        if model is not None:
            raise InputFileError("--model is for --engine sam (GrabCut needs no model file)")
        return GrabCutEngine()
    if name != "sam":
        raise InputFileError(f"unknown engine {name!r}: use one of {', '.join(ENGINES)}")
    if model is None:
        raise InputFileError("--engine sam needs --model PATH (the SAM ONNX encoder and decoder)")
    return SamEngine(SamModel.load(Path(model)))

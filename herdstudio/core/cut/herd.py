"""Herd-aware cutting: the animals already cut in a photo are the prior for the next one.

``herd_cut`` is ``segmentation.grabcut`` plus what the view's accepted cut-outs
(``members``) bring (measured in benchmarks/bench_herd_cut.py):

1. **Accepted pixels are sure background** (``avoid_accepted``): ``GC_BGD`` in the
   working label map, and removed from the full-resolution mask, so a new cut never takes
   an animal already cut. A user's stroke always wins: strokes are painted after the
   exclusion, and pixels under a foreground stroke are never removed.
2. **The herd's colours** (``color``): a strip of the members' pixels (sorted by
   lightness, so the strip is smooth and barely changes GrabCut's contrast term) is
   appended below the working image as sure foreground, so GrabCut's foreground colour
   model holds the herd's colours at every iteration.
3. **A shape prior** (``shape``, see ``shape_prior``): every member's silhouette, and its
   mirror image, scaled into the new rectangle; per member the orientation that
   correlates better with the colour evidence, weighted by that agreement. It is used
   when the colour cut fills much less of the rectangle than the herd fills its boxes, or
   spans little of it -- how GrabCut fails on a herd (a leg, or nothing, where the
   background has the animals' tones). The prior then sets the start labels (log-odds
   plus colour) and a sure-foreground core where it is near 1, and of the candidates
   (colour cut, prior cut, centre-seeded cut) the one agreeing best with it is kept. A
   good colour cut is left alone, so no animal is bent towards another's pose.
4. **Neighbours not cut yet**: where the cut runs along a side of the rectangle into
   herd-coloured pixels just outside it (``SPILL_SHARE``), it has run into a neighbour
   (an animal the user boxed ends inside its box); that side gets a band of probable
   background (``SPILL_BAND``) and GrabCut runs again.

With no members and no ``initial`` it *is* ``grabcut`` (the first animal of a photo).
``initial`` (a snapshot's own mask, for "edit again") replaces the rectangle's start
labels. A refine (``previous``) continues from the stored label map, which holds the
exclusion; the colour strip is not kept for refines (GrabCut refits to the cut itself).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from herdstudio.core.cut import grabcut_request, grabcut_steps, grabcut_work
from herdstudio.core.cut import initial as cut_init
from herdstudio.core.cut import segmentation as seg
from herdstudio.core.cut.cleanup import crop_to_mask, mask_to_bbox
from herdstudio.core.cut.shape_prior import Member, herd_shape_prior, prior_labels
from herdstudio.core.cut.strokes import Stroke, stroke_footprint
from herdstudio.core.project.model import Progress, RngLike

Box = tuple[int, int, int, int]

STRIP_SHARE = 0.5
"""Herd colour samples appended: at most this share of the crop's pixel count."""
SHAPE_TRIGGER = 0.35
"""The prior is tried when a cut fills less than this share of the herd's median fill
(of their tight boxes; a rectangle is looser, hence the low share) ..."""
SPAN_TRIGGER = 0.5
"""... or when the cut's bounding box covers less than this share of the rectangle."""
SPILL_SHARE = 0.25
"""A side where more than this share of the box's edge is cut into herd colour outside ..."""
SPILL_BAND = 0.15
"""... is cut again with a probable-background band of this share of the box inside it,"""
SPILL_KEEP = 0.5
"""... kept unless it loses more than half of the cut."""


@dataclass(frozen=True)
class HerdOptions:
    """Which herd priors a cut uses (all on by default; the cut panel has a toggle).

    Attributes
    ----------
    avoid_accepted : bool
        The accepted animals' pixels are sure background.
    colour : bool
        The herd's colours join the foreground model (a strip below the working image).
    shape : bool
        The shape prior may be used when the colour cut fails.
    """

    avoid_accepted: bool = True
    color: bool = True
    shape: bool = True


def _working_mask(full: np.ndarray, work: grabcut_work.Work) -> np.ndarray:
    """A photo-sized bool mask resampled onto the crop's working grid."""
    x0, y0, x1, y1 = work.crop
    h, w = work.pixels.shape[:2]
    crop = full[y0:y1, x0:x1].astype(np.uint8) * 255
    return cut_init.shrink(crop, (w, h)) > 127


def _strip(image: np.ndarray, members: Sequence[Member], count: int, rng: np.random.Generator):
    """Up to ``count`` Lab pixels from inside the members (as the working image), by L."""
    samples = []
    for member in members:
        x, y, w, h = member.bbox
        scale = min(1.0, grabcut_work.DEFAULT_MAX_SIDE / max(w, h))
        size = (max(1, round(w * scale)), max(1, round(h * scale)))
        lab = cut_init.working_image(image[y : y + h, x : x + w], size)
        inside = cv2.resize(member.mask.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST)
        inside = cv2.erode(inside, np.ones((3, 3), np.uint8)) > 0
        samples.append(lab[inside])
    pixels = np.concatenate(samples) if samples else np.zeros((0, 3), np.uint8)
    if len(pixels) == 0:
        return None
    if len(pixels) > count:
        pixels = pixels[rng.choice(len(pixels), count, replace=False)]
    return pixels[np.argsort(pixels[:, 0], kind="stable")]


@dataclass(frozen=True, eq=False)
class _Setup:
    """A herd-aware cut's working image, start labels and the herd colour strip below."""

    work: grabcut_work.Work
    box: Box
    labels: np.ndarray
    excluded: np.ndarray
    augmented: grabcut_work.Work
    extra: int

    @classmethod
    def of(cls, image, rect, members, initial, options, max_side, rng) -> _Setup:
        shape = image.shape[:2]
        work = grabcut_work.Work.of(image, grabcut_request.crop_box(rect, shape), max_side)
        box = work.box(rect)
        labels = cut_init.rect_labels(work.pixels.shape[:2], box)
        if initial is not None:  # "edit again": start from the snapshot's own mask
            labels[labels == cv2.GC_PR_FGD] = cv2.GC_PR_BGD
            labels[_working_mask(initial, work) & (labels != cv2.GC_BGD)] = cv2.GC_PR_FGD
        excluded = np.zeros(labels.shape, bool)
        if options.avoid_accepted and members:
            excluded = work.on_grid([(m.mask, m.bbox) for m in members])
            labels[excluded] = cv2.GC_BGD
        count = int(STRIP_SHARE * work.pixels.shape[0] * work.pixels.shape[1])
        strip = _strip(image, members, count, rng) if options.color else None
        if strip is None:
            return cls(work, box, labels, excluded, work, 0)
        width = work.pixels.shape[1]
        rows = math.ceil(len(strip) / width)
        block = np.repeat(strip[-1:], rows * width, axis=0)
        block[: len(strip)] = strip
        pixels = np.concatenate([work.pixels, work.pixels[-1:], block.reshape(rows, width, 3)])
        augmented = grabcut_work.Work(work.crop, work.scale_xy, np.ascontiguousarray(pixels))
        return cls(work, box, labels, excluded, augmented, rows + 1)

    def background_like(self, start: np.ndarray, strokes) -> np.ndarray:
        """``start`` with the most background-like inside pixels as probable background
        (``initial.mark_background_like``), judged by a background model that has not
        learnt the accepted animals' colours (they are the new animal's colours too)."""
        fit = start.copy()
        fit[self.excluded & (fit == cv2.GC_BGD)] = cv2.GC_PR_FGD
        background = grabcut_steps.fit_models(self.augmented, self.padded(fit))[0]
        free = ~self.work.footprint(strokes) & ~self.excluded
        return cut_init.mark_background_like(start, self.work.pixels, background, free)

    def padded(self, labels: np.ndarray) -> np.ndarray:
        """``labels`` with the strip's rows below: one sure-background row, then sure fg."""
        if not self.extra:
            return labels
        tail = np.full((self.extra, labels.shape[1]), cv2.GC_FGD, np.uint8)
        tail[0] = cv2.GC_BGD
        return np.concatenate([labels, tail])

    def crop_rows(self, labels: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(labels[: self.work.pixels.shape[0]])

    def run(self, start: np.ndarray, iterations: int, steps: grabcut_work.Steps) -> np.ndarray:
        """GrabCut from ``start`` on the augmented image; the crop's final labels."""
        labels = self.padded(start)
        models = grabcut_steps.fit_models(self.augmented, labels)
        return self.crop_rows(
            grabcut_steps.iterate(self.augmented, labels, models, iterations, steps)
        )

    def seeded(self, strokes, iterations: int, steps: grabcut_work.Steps) -> np.ndarray:
        """GrabCut again with a sure-foreground core at the rectangle's centre."""
        steps.total += iterations
        start = self.work.paint(cut_init.core_labels(self.labels, self.box), strokes)
        return self.run(start, iterations, steps)

    def evidence(self) -> np.ndarray:
        """The colour log-likelihood ratio (herd vs surroundings) inside the box."""
        bgd, fgd = grabcut_steps.fit_models(self.augmented, self.padded(self.labels.copy()))
        x0, y0, x1, y1 = self.box
        inside = self.work.pixels[y0:y1, x0:x1].reshape(-1, 3)
        ratio = cut_init.gmm_log_likelihood(fgd, inside) - cut_init.gmm_log_likelihood(bgd, inside)
        return ratio.reshape(y1 - y0, x1 - x0)

    def spill_sides(self, labels: np.ndarray) -> list[str]:
        """The rectangle's sides where the cut runs into herd-coloured pixels outside it:
        an animal the user boxed ends inside its box, a neighbour does not."""
        if not self.extra and np.count_nonzero(labels & 1) < grabcut_steps.MIN_SAMPLES:
            return []  # nothing found and no herd colours: no colour model to judge by
        bgd, fgd = grabcut_steps.fit_models(self.augmented, self.padded(labels.copy()))
        pixels = self.work.pixels.reshape(-1, 3)
        ratio = cut_init.gmm_log_likelihood(fgd, pixels) - cut_init.gmm_log_likelihood(bgd, pixels)
        animal = (ratio > 0).reshape(labels.shape[:2]) & ~self.excluded
        fg = (labels & 1).astype(bool)
        x0, y0, x1, y1 = self.box
        h, w = labels.shape[:2]
        sides = []
        for side, inner, outer, length in (
            ("left", fg[y0:y1, x0], animal[y0:y1, x0 - 1] if x0 > 0 else None, y1 - y0),
            ("right", fg[y0:y1, x1 - 1], animal[y0:y1, x1] if x1 < w else None, y1 - y0),
            ("top", fg[y0, x0:x1], animal[y0 - 1, x0:x1] if y0 > 0 else None, x1 - x0),
            ("bottom", fg[y1 - 1, x0:x1], animal[y1, x0:x1] if y1 < h else None, x1 - x0),
        ):
            if outer is not None and np.count_nonzero(inner & outer) > SPILL_SHARE * length:
                sides.append(side)
        return sides

    def banded(self, sides: list[str]) -> np.ndarray:
        """The start labels with a probable-background band inside the given sides."""
        labels = self.labels.copy()
        x0, y0, x1, y1 = self.box
        bx, by = max(2, round(SPILL_BAND * (x1 - x0))), max(2, round(SPILL_BAND * (y1 - y0)))
        regions = {
            "left": (slice(y0, y1), slice(x0, x0 + bx)),
            "right": (slice(y0, y1), slice(x1 - bx, x1)),
            "top": (slice(y0, y0 + by), slice(x0, x1)),
            "bottom": (slice(y1 - by, y1), slice(x0, x1)),
        }
        for side in sides:
            part = labels[regions[side]]
            part[part == cv2.GC_PR_FGD] = cv2.GC_PR_BGD
        return labels

    def found(self, labels: np.ndarray) -> float:
        """The share of the rectangle that ``labels`` call foreground."""
        x0, y0, x1, y1 = self.box
        return float(np.count_nonzero(labels[y0:y1, x0:x1] & 1)) / ((x1 - x0) * (y1 - y0))

    def spans(self, labels: np.ndarray) -> float:
        """The share of the rectangle covered by the foreground's bounding box."""
        x0, y0, x1, y1 = self.box
        box = mask_to_bbox(labels[y0:y1, x0:x1] & 1)
        return 0.0 if box is None else box[2] * box[3] / ((x1 - x0) * (y1 - y0))

    def agreement(self, labels: np.ndarray, prior: np.ndarray) -> float:
        """Soft IoU of the foreground inside the box with the shape prior."""
        x0, y0, x1, y1 = self.box
        fg = (labels[y0:y1, x0:x1] & 1).astype(np.float32)
        return float(np.minimum(fg, prior).sum() / max(1e-6, np.maximum(fg, prior).sum()))


def _median_fill(members: Sequence[Member]) -> float:
    return float(np.median([m.mask.mean() for m in members])) if members else 0.0


def _propose(image, rect, strokes, members, initial, options, iterations, max_side, steps, rng):
    """A first herd-aware cut: the working image and its final labels (module docstring)."""
    setup = _Setup.of(image, rect, members, initial, options, max_side, rng)
    work, box = setup.work, setup.box
    start = work.paint(setup.labels, strokes)
    if initial is None:
        start = setup.background_like(start, strokes)
    labels = setup.run(start, iterations, steps)
    again = min(iterations, grabcut_steps.RETRY_ITERATIONS)  # the reruns below start near an answer
    sides = setup.spill_sides(labels) if members and initial is None else []
    if sides:  # it ran into a neighbour: start again with a band of background there
        steps.total += again
        trimmed = setup.run(work.paint(setup.banded(sides), strokes), again, steps)
        if setup.found(trimmed) >= SPILL_KEEP * setup.found(labels):
            labels = trimmed
    seeded = setup.found(labels) < seg.COLLAPSE_FRACTION and not any(
        s.label == "fg" for s in strokes
    )
    small = setup.found(labels) < SHAPE_TRIGGER * _median_fill(members)
    if (options.shape and members and initial is None) and (
        small or setup.spans(labels) < SPAN_TRIGGER
    ):
        steps.total += again
        evidence = setup.evidence()
        prior = herd_shape_prior(members, (box[2] - box[0], box[3] - box[1]), evidence)
        shaped = prior_labels(setup.labels, box, prior, evidence)
        candidates = [labels, setup.run(work.paint(shaped, strokes), again, steps)]
        if seeded or (not strokes and setup.spans(labels) < seg.PLAUSIBLE_SPAN):
            candidates.append(setup.seeded(strokes, again, steps))
        return work, max(candidates, key=lambda c: setup.agreement(c, prior))
    if seeded:  # found nothing: seed a core at the centre, as grabcut does
        labels = setup.seeded(strokes, again, steps)
    return work, labels


def herd_cut(
    image: np.ndarray,
    rect: Sequence[float],
    *,
    members: Sequence[Member] = (),
    strokes: Sequence[Stroke] = (),
    previous: grabcut_work.CutResult | None = None,
    initial: np.ndarray | None = None,
    options: HerdOptions = HerdOptions(),  # noqa: B008 - frozen, so safe as a default
    iterations: int = 5,
    max_side: int = grabcut_work.DEFAULT_MAX_SIDE,
    progress: Progress | None = None,
    rng: RngLike = 0,
) -> grabcut_work.CutResult:
    """Cut the animal in ``rect`` with the view's accepted ``members`` as prior.

    Without members and ``initial`` this is ``segmentation.grabcut``.

    Parameters
    ----------
    image : (H, W, 3) or (H, W, 4) uint8 ndarray
        The photo, RGB.
    rect : (x, y, w, h)
        The box around the animal, photo pixels.
    members : sequence of Member
        The view's accepted cut-outs (bool mask covering its bbox).
    strokes, previous, iterations, max_side, progress, rng
        As ``segmentation.grabcut``.
    initial : (H, W) bool ndarray, optional
        A mask to start from instead of the rectangle (a snapshot edited again; not
        among ``members``).
    options : HerdOptions
        Which herd priors to use.

    Returns
    -------
    CutResult
        As ``segmentation.grabcut``; accepted pixels are never in it (unless under a
        foreground stroke, or ``options.avoid_accepted`` is off).

    Raises
    ------
    ImageError, MaskError, Cancelled
        As ``segmentation.grabcut``.
    """
    members = tuple(m for m in members if m.mask.any())
    if not members and initial is None:
        return seg.grabcut(
            image,
            rect,
            strokes=strokes,
            previous=previous,
            iterations=iterations,
            max_side=max_side,
            progress=progress,
            rng=rng,
        )
    start = grabcut_request.start_cut(
        image, rect, strokes, previous, iterations, max_side, progress, rng
    )
    generator = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    if start.new is None:
        work, labels = _propose(
            start.image,
            start.rect,
            start.strokes,
            members,
            initial,
            options,
            iterations,
            max_side,
            start.steps,
            generator,
        )
    else:
        work, labels = grabcut_steps.refine_labels(
            previous.state, start.new, iterations, start.steps
        )
    result = grabcut_steps.finish_cut(start, work, labels)
    if options.avoid_accepted:
        result = _without_members(result, members, start.strokes)
    return result


def _without_members(
    result: grabcut_work.CutResult, members: Sequence[Member], strokes: Sequence[Stroke]
) -> grabcut_work.CutResult:
    """The result minus accepted pixels, except where a foreground stroke paints."""
    if result.is_empty:
        return result
    x, y, w, h = result.bbox
    taken = np.zeros((h, w), bool)
    for member in members:
        mx, my, mw, mh = member.bbox
        ax0, ay0, ax1, ay1 = max(x, mx), max(y, my), min(x + w, mx + mw), min(y + h, my + mh)
        if ax1 > ax0 and ay1 > ay0:
            part = member.mask[ay0 - my : ay1 - my, ax0 - mx : ax1 - mx]
            taken[ay0 - y : ay1 - y, ax0 - x : ax1 - x] |= part
    adds = [s for s in strokes if s.adds]
    if adds:
        taken &= ~stroke_footprint((h, w), adds, offset=(x, y))
    if not (taken & result.mask).any():
        return result
    mask, bbox = crop_to_mask(result.mask & ~taken, offset=(x, y))
    return grabcut_work.CutResult(mask, bbox, result.state)

"""Cutting a herd together: every pixel goes to one animal or to the background.

``joint_cut`` is a multi-label GrabCut: one label per rectangle (``rects``), one per
earlier cut that may give pixels back (``free`` members), the background, and one fixed
label for the locked accepted animals (their pixels stay theirs). Each animal has its
own colour model (GrabCut's 5-component GMM) blended with the herd's (all animals'
pixels: one species looks alike; ``own_weight``), the background one; a label may only
sit inside its rectangle (a free member only inside its own mask: it can only shrink);
foreground strokes fix pixels to their animal, background strokes bar it. Labels start
as the rectangles (an overlap goes to the nearer centre) and, as GrabCut does, models
and labels are fitted in turn (``iterations``), the labels by alpha-expansion
(``expansion``) with GrabCut's contrast-sensitive Potts term, so borders between
touching animals follow the photo's edges.

Two animals of one colour that touch are then split where the edge between them is,
whatever order they were boxed in: no rectangle is left empty because an earlier cut
took its animal (the old order-dependent failure, see benchmarks/bench_herd_cut.py).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

from herdstudio.core.cut import edges as cut_edges
from herdstudio.core.cut import expansion, grabcut_request, grabcut_steps, grabcut_work
from herdstudio.core.cut.cleanup import clean_mask, crop_to_mask, mask_to_bbox
from herdstudio.core.cut.initial import gmm_log_likelihood
from herdstudio.core.cut.shape_prior import Member
from herdstudio.core.cut.strokes import Stroke
from herdstudio.core.errors import MaskError
from herdstudio.core.project.model import Progress, RngLike

Box = tuple[int, int, int, int]

JOINT_MAX_SIDE = 400
"""Longest side of the joint cut's working image (all the boxes together)."""
OWN_WEIGHT = 0.5
"""Share of an animal's own colour model in its blend with the herd's."""
CENTRE_WEIGHT = 3.0
"""Cost per box unit of distance from an animal's box centre (breaks colour ties between
animals of one colour: a pixel goes to the animal whose box it is more central in)."""
SAMPLES = 20_000
"""At most this many pixels per colour model fit."""


@dataclass(frozen=True)
class JointResult:
    """The animals of a joint cut, and what free members gave back to them.

    Attributes
    ----------
    animals : tuple of Member or None
        ``animals[i]`` is the cut of ``rects[i]``; None: nothing found.
    retaken : dict of int to Member
        For each free member (by index in ``members``) that gave pixels back, its new,
        smaller cut (never an empty one).
    taken : dict of int to int
        For the same indices, the number of pixels it gave.
    """

    animals: tuple[Member | None, ...]
    retaken: dict[int, Member] = field(default_factory=dict)
    taken: dict[int, int] = field(default_factory=dict)


def _full(members: Sequence[Member], frame: Box) -> np.ndarray:
    """The members' pixels on a canvas covering ``frame`` (x0, y0, x1, y1 photo pixels):
    the joint cut's crop, so a 24 MP photo costs no photo-sized arrays."""
    fx0, fy0, fx1, fy1 = frame
    out = np.zeros((fy1 - fy0, fx1 - fx0), bool)
    for m in members:
        x, y, w, h = m.bbox
        x0, y0, x1, y1 = max(x, fx0), max(y, fy0), min(x + w, fx1), min(y + h, fy1)
        if x1 > x0 and y1 > y0:
            out[y0 - fy0 : y1 - fy0, x0 - fx0 : x1 - fx0] |= m.mask[
                y0 - y : y1 - y, x0 - x : x1 - x
            ]
    return out


def _on_grid(pieces: Sequence[Member], work: grabcut_work.Work) -> np.ndarray:
    """The pieces' pixels resampled onto the working grid."""
    return work.on_grid([(m.mask, m.bbox) for m in pieces])


def _union(boxes: Sequence[Box]) -> Box:
    x0 = min(b[0] for b in boxes)
    y0 = min(b[1] for b in boxes)
    x1 = max(b[0] + b[2] for b in boxes)
    y1 = max(b[1] + b[3] for b in boxes)
    return x0, y0, x1 - x0, y1 - y0


@dataclass
class _Problem:
    """The working grid, each label's allowed pixels and window, the start labels."""

    work: grabcut_work.Work
    allowed: list[np.ndarray]  # per label (0 = background), bool on the grid
    windows: list[expansion.Window | None]
    labels: np.ndarray
    fixed: np.ndarray  # bool: pixels of the locked label (last label) when present
    centres: list  # per animal label: box centre x, y and size w, h (working pixels)


def _window(mask: np.ndarray) -> expansion.Window | None:
    box = mask_to_bbox(mask)
    if box is None:
        return None
    x, y, w, h = box
    hh, ww = mask.shape
    return max(0, y - 1), min(hh, y + h + 1), max(0, x - 1), min(ww, x + w + 1)


def _setup(image, rects, members, free, strokes, start, max_side) -> _Problem:
    shape = image.shape[:2]
    free_members = [members[i] for i in free]
    locked = [m for i, m in enumerate(members) if i not in set(free)]
    crop = grabcut_request.crop_box(_union([*rects, *(m.bbox for m in free_members)]), shape)
    work = grabcut_work.Work.of(image, crop, max_side)
    grid = work.pixels.shape[:2]
    fixed = _on_grid(locked, work) if locked else np.zeros(grid, bool)
    allowed, centres = [np.ones(grid, bool)], []
    for i, rect in enumerate(rects):
        x0, y0, x1, y1 = work.box(rect)
        inside = np.zeros(grid, bool)
        inside[max(0, y0) : y1, max(0, x0) : x1] = True
        if strokes and strokes[i]:
            inside &= ~work.footprint([s for s in strokes[i] if not s.adds])
        allowed.append(inside & ~fixed)
        centres.append(((x0 + x1) / 2, (y0 + y1) / 2, max(1, x1 - x0), max(1, y1 - y0)))
    for member in free_members:
        own = _on_grid([member], work) & ~fixed
        allowed.append(own)
        x0, y0, x1, y1 = work.box(member.bbox)
        centres.append(((x0 + x1) / 2, (y0 + y1) / 2, max(1, x1 - x0), max(1, y1 - y0)))
    labels = _start_labels(allowed, centres, grid)
    if start is not None:  # from given cuts, whose outline stays: only owners change
        labels = _own_labels(allowed, start, len(rects), shape, work, centres)
    for i in range(len(rects)):  # foreground strokes: their animal's, whatever else
        if strokes and strokes[i]:
            sure = work.footprint([s for s in strokes[i] if s.adds]) & ~fixed
            for j, other in enumerate(allowed):
                if j != i + 1:
                    other &= ~sure
            allowed[i + 1] |= sure
            labels[sure] = i + 1
    windows: list[expansion.Window | None] = [_window(~fixed & np.any(allowed[1:], axis=0))]
    windows += [_window(a) for a in allowed[1:]]
    if locked:
        allowed[0] = allowed[0] & ~fixed
        allowed.append(fixed)
        windows.append(None)
        labels[fixed] = len(allowed) - 1
    return _Problem(work, allowed, windows, labels, fixed, centres)


def _own_labels(allowed, start, count: int, shape, work: grabcut_work.Work, centres) -> np.ndarray:
    """Start labels from the free members' masks and the ``start`` cuts over them; every
    label is then confined to the start's union (the animals' pixels), and a rectangle
    without a start cut begins with the union's pixels nearest its centre."""
    labels = np.zeros(allowed[0].shape, np.int64)
    for label in range(count + 1, len(allowed)):
        labels[allowed[label]] = label
    for i, piece in enumerate(start):
        if piece is not None:
            labels[_on_grid([piece], work) & allowed[i + 1]] = i + 1
    union = labels > 0
    allowed[0] &= ~union
    for inside in allowed[1:]:
        inside &= union
    nearest = _start_labels(allowed, centres, labels.shape)
    for i, piece in enumerate(start):
        if piece is None:
            labels[nearest == i + 1] = i + 1
    return labels


def _start_labels(allowed: list[np.ndarray], centres, grid: tuple[int, int]) -> np.ndarray:
    """Each allowed pixel to the label whose box centre is nearest (in box units)."""
    rows, cols = np.indices(grid, dtype=np.float32)
    best = np.full(grid, np.inf, np.float32)
    labels = np.zeros(grid, np.int64)
    for label, (cx, cy, w, h) in enumerate(centres, start=1):
        distance = np.abs(cols + 0.5 - cx) / w + np.abs(rows + 0.5 - cy) / h
        better = allowed[label] & (distance < best)
        best[better] = distance[better]
        labels[better] = label
    return labels


def _fit(pixels: np.ndarray, others: np.ndarray, rng: np.random.Generator) -> np.ndarray | None:
    """GrabCut's foreground GMM (1, 65) fitted to ``pixels`` (N, 3), or None if too few."""
    if len(pixels) < grabcut_steps.MIN_SAMPLES or len(others) < grabcut_steps.MIN_SAMPLES:
        return None
    if len(pixels) > SAMPLES:
        pixels = pixels[rng.choice(len(pixels), SAMPLES, replace=False)]
    if len(others) > SAMPLES // 4:
        others = others[rng.choice(len(others), SAMPLES // 4, replace=False)]
    row = np.ascontiguousarray(np.concatenate([pixels, others])[None])
    labels = np.full(row.shape[:2], cv2.GC_PR_BGD, np.uint8)
    labels[0, : len(pixels)] = cv2.GC_PR_FGD
    models = (np.zeros((1, 65)), np.zeros((1, 65)))
    cv2.grabCut(row, labels, None, *models, 0, cv2.GC_INIT_WITH_MASK)
    return models[1]


def _costs(problem: _Problem, own_weight: float, rng: np.random.Generator) -> np.ndarray:
    """Per-label costs: -log colour likelihood where allowed, ``BARRED`` elsewhere."""
    pixels, labels = problem.work.pixels, problem.labels
    count = len(problem.allowed)
    animal = (labels > 0) & ~problem.fixed
    herd = _fit(pixels[animal], pixels[~animal], rng)
    background = _fit(pixels[labels == 0], pixels[animal], rng)
    costs = np.full((count, *labels.shape), expansion.BARRED, np.float32)
    for label, window in enumerate(problem.windows):
        if window is None:
            costs[label][problem.allowed[label]] = 0.0
            continue
        y0, y1, x0, x1 = window
        part = pixels[y0:y1, x0:x1].reshape(-1, 3)
        if label == 0:
            model = background
        else:
            own = _fit(pixels[labels == label], pixels[labels != label], rng)
            model = own if own is not None else herd
        if model is None:
            continue
        log_p = gmm_log_likelihood(model, part)
        if label and herd is not None:
            log_p = np.logaddexp(
                np.log(own_weight) + log_p, np.log1p(-own_weight) + gmm_log_likelihood(herd, part)
            )
        cost = costs[label, y0:y1, x0:x1]
        ok = problem.allowed[label][y0:y1, x0:x1]
        value = -log_p.reshape(ok.shape)
        if label:
            value = value + _centre_cost(problem.centres[label - 1], window)
        cost[ok] = np.minimum(value[ok], expansion.BARRED / 10)
    return costs


def _centre_cost(centre, window: expansion.Window) -> np.ndarray:
    """``CENTRE_WEIGHT`` times the L1 distance from the box centre, in box half-sizes."""
    cx, cy, w, h = centre
    y0, y1, x0, x1 = window
    rows, cols = np.mgrid[y0:y1, x0:x1].astype(np.float32) + 0.5
    return CENTRE_WEIGHT * (np.abs(cols - cx) / w + np.abs(rows - cy) / h) * 2


def _to_photo(image, problem: _Problem, label: int, clip: np.ndarray) -> np.ndarray | None:
    """The label's pixels at the photo's resolution on the crop's canvas, inside ``clip``."""
    work = problem.work
    fg = clean_mask(problem.labels == label)
    box = mask_to_bbox(fg)
    if box is None:
        return None
    x, y, w, h = box
    region = cut_edges.refine_region((x, y, x + w, y + h), work.crop, work.scale_xy)
    part = cut_edges.full_resolution_mask(image, fg, work.crop, work.scale_xy, region)
    out = np.zeros(clip.shape, bool)
    cx, cy = work.crop[:2]
    out[region[1] - cy : region[3] - cy, region[0] - cx : region[2] - cx] = part
    return out & clip


def joint_cut(
    image: np.ndarray,
    rects: Sequence[Sequence[float]],
    *,
    members: Sequence[Member] = (),
    free: Sequence[int] = (),
    strokes: Sequence[Sequence[Stroke]] | None = None,
    start: Sequence[Member | None] | None = None,
    iterations: int = 4,
    own_weight: float = OWN_WEIGHT,
    gamma: float = expansion.GAMMA,
    max_side: int = JOINT_MAX_SIDE,
    progress: Progress | None = None,
    rng: RngLike = 0,
) -> JointResult:
    """Cut the animals of ``rects`` together (module docstring).

    Parameters
    ----------
    image : (H, W, 3) or (H, W, 4) uint8 ndarray
        The photo, RGB.
    rects : sequence of (x, y, w, h)
        One box per animal, photo pixels.
    members : sequence of Member
        The view's accepted cut-outs: those at the indices ``free`` may give pixels back
        to a new animal (never gain any), the others are locked.
    free : sequence of int
        Indices in ``members`` of the unlocked cut-outs.
    strokes : sequence of sequence of Stroke, optional
        ``strokes[i]`` are the strokes of ``rects[i]``.
    start : sequence of Member or None, optional
        Cuts to start from, one per rectangle; their union's outline stays.
    iterations : int
        Rounds of colour-model fits and alpha-expansion.
    own_weight, gamma : float
        The animal's own colour model's share; the contrast term's weight.
    max_side : int
        The longer side of the working image (all boxes together).
    progress : callable ``(done, total) -> None``, optional
        Called after each round; may raise ``Cancelled``.
    rng : numpy.random.Generator, int or None
        Seeds the colour-model fits.

    Returns
    -------
    JointResult
        The animals' cuts and the take-backs.

    Raises
    ------
    ImageError, MaskError
        An unusable photo; no rectangle, or one outside the photo.
    """
    image = grabcut_request.check_image(image)
    if not rects:
        raise MaskError("no rectangle to cut: draw or propose a box around each animal")
    shape = image.shape[:2]
    boxes = [grabcut_request.check_rect(r, shape) for r in rects]
    members = list(members)
    generator = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    grabcut_request.seed_opencv(rng)
    problem = _setup(image, boxes, members, list(free), strokes, start, max_side)
    pairs = expansion.pair_weights(problem.work.pixels, gamma=gamma)
    for step in range(iterations):
        costs = _costs(problem, own_weight, generator)
        problem.labels = expansion.alpha_expansion(
            problem.labels, costs, pairs, problem.windows, cycles=1
        )
        if progress is not None:
            progress(step + 1, iterations + 1)
    result = _results(image, problem, boxes, members, list(free), start)
    if progress is not None:
        progress(iterations + 1, iterations + 1)
    return result


def _minus(piece: Member, canvas: np.ndarray, frame: Box) -> Member | None:
    """``piece`` without the True pixels of ``canvas`` (covering ``frame``); None if emptied."""
    x, y, w, h = piece.bbox
    taken = np.zeros((h, w), bool)
    fx0, fy0 = frame[:2]
    x0, y0 = max(x, fx0), max(y, fy0)
    x1, y1 = min(x + w, frame[2]), min(y + h, frame[3])
    if x1 > x0 and y1 > y0:
        taken[y0 - y : y1 - y, x0 - x : x1 - x] = canvas[y0 - fy0 : y1 - fy0, x0 - fx0 : x1 - fx0]
    mask, bbox = crop_to_mask(piece.mask & ~taken, offset=(x, y))
    return Member(mask, bbox) if mask.size else None


def _piece(canvas: np.ndarray, frame: Box) -> Member:
    return Member(*crop_to_mask(canvas, offset=frame[:2]))


def _results(image, problem, boxes, members, free, start) -> JointResult:
    """The photo-resolution cuts; free members lose exactly what the new animals took.
    A rectangle the joint cut left empty keeps its start cut (taken from the others)."""
    frame = problem.work.crop
    locked = _full([m for i, m in enumerate(members) if i not in set(free)], frame)
    given = locked.copy()
    animals: list[Member | None] = []
    for i, (x, y, w, h) in enumerate(boxes):
        clip = _full([Member(np.ones((h, w), bool), (x, y, w, h))], frame)
        full = _to_photo(image, problem, i + 1, clip & ~given)
        if full is None or not full.any():
            animals.append(None)
            continue
        given |= full
        animals.append(_piece(full, frame))
    for i, piece in enumerate(animals):
        if piece is None and start is not None and start[i] is not None:
            back = _minus(start[i], locked, frame)
            if back is not None:
                claimed = _full([back], frame)
                animals = [a if a is None else _minus(a, claimed, frame) for a in animals]
                animals[i] = back
                given |= claimed
    new = given & ~locked
    retaken, taken = {}, {}
    for index in free:
        member = members[index]
        lost = _full([member], frame) & new
        if not lost.any():
            continue
        kept = _minus(member, new, frame)
        if kept is None:  # never take all of an earlier cut: it keeps its pixels
            claimed = _full([member], frame)
            animals = [a if a is None else _minus(a, claimed, frame) for a in animals]
            new &= ~claimed
            continue
        retaken[index] = kept
        taken[index] = int(np.count_nonzero(lost))
    return JointResult(tuple(animals), retaken, taken)

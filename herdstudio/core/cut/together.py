"""Cutting several boxes of a herd, and a rectangle whose animal an earlier cut took.

``cut_all`` is what "Cut all boxes" and ``herdstudio cut --rects/--all-proposals`` run:
every box cut herd-aware left to right (``herd.herd_cut``, the animals cut so far are
background and prior; a box left empty is cut again as if they were not), then
``joint.joint_cut`` with those cuts as start decides, where boxes overlap, which animal
owns each pixel (the outline of the herd stays; the owners follow the edges between
animals; a box it leaves empty keeps its own cut), and the view's unlocked cut-outs
(``free``) may give back pixels they had taken from a new animal.

``cut_one`` is a single rectangle: ``herd_cut``; only when that finds nothing while
unlocked cut-outs overlap the rectangle (they took the animal, and their pixels were sure
background) is it cut again as if they had not been cut, and ``joint_cut`` shares out the
pixels both claim, so a drawn rectangle is not refused because an earlier cut took it.
When unlocked cut-outs already cover most of the rectangle's centre (``TAKEN_CORE``) the
first cut is skipped: it could only find nothing, and on 24 MP it costs a second.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from herdstudio.core.cut import grabcut_request, grabcut_steps, grabcut_work
from herdstudio.core.cut.herd import HerdOptions, herd_cut
from herdstudio.core.cut.joint import JointResult, joint_cut
from herdstudio.core.cut.shape_prior import Member
from herdstudio.core.cut.strokes import Stroke
from herdstudio.core.errors import MaskError
from herdstudio.core.project.model import Progress, RngLike

Box = tuple[int, int, int, int]
ALL_TOO = HerdOptions(avoid_accepted=False)
"""A cut that may take accepted pixels (the joint cut then shares them out)."""
TAKEN_CORE = 0.5
"""Unlocked cut-outs covering more than this share of the rectangle's central half (each
way) took its animal: ``cut_one`` goes straight to the cut that may take their pixels."""


def boxes_overlap(a: Box, b: Box) -> bool:
    """True when two boxes share a pixel.

    Parameters
    ----------
    a, b : tuple of int
        Boxes (x, y, w, h) in photo pixels.

    Returns
    -------
    bool
    """
    return a[0] < b[0] + b[2] and b[0] < a[0] + a[2] and a[1] < b[1] + b[3] and b[1] < a[1] + a[3]


def _core_taken(members: Sequence[Member], near: Sequence[int], box: Box) -> float:
    """The share of ``box``'s central half (each way) that the members ``near`` cover."""
    x, y, w, h = box
    x0, y0, x1, y1 = x + w // 4, y + h // 4, x + w - w // 4, y + h - h // 4
    core = np.zeros((max(1, y1 - y0), max(1, x1 - x0)), bool)
    for i in near:
        mx, my, mw, mh = members[i].bbox
        ax0, ay0, ax1, ay1 = max(x0, mx), max(y0, my), min(x1, mx + mw), min(y1, my + mh)
        if ax1 > ax0 and ay1 > ay0:
            part = members[i].mask[ay0 - my : ay1 - my, ax0 - mx : ax1 - mx]
            core[ay0 - y0 : ay1 - y0, ax0 - x0 : ax1 - x0] |= part
    return float(core.mean())


def _piece(result: grabcut_work.CutResult) -> Member | None:
    return None if result.is_empty else Member(result.mask, result.bbox)


def cut_all(
    image: np.ndarray,
    rects: Sequence[Sequence[float]],
    *,
    members: Sequence[Member] = (),
    free: Sequence[int] = (),
    iterations: int = 5,
    max_side: int = grabcut_work.DEFAULT_MAX_SIDE,
    progress: Progress | None = None,
    rng: RngLike = 0,
) -> JointResult:
    """Cut every rectangle of ``rects`` together (module docstring).

    Parameters
    ----------
    image : (H, W, 3) or (H, W, 4) uint8 ndarray
        The photo, RGB.
    rects : sequence of (x, y, w, h)
        The boxes, photo pixels.
    members : sequence of Member
        The view's accepted cut-outs (bool mask covering its bbox).
    free : sequence of int
        Indices in ``members`` of the unlocked ones, which may give pixels back.
    iterations, max_side, rng
        As ``herd.herd_cut``.
    progress : callable ``(done, total) -> None``, optional
        Called after each box and at the end; may raise ``Cancelled``.

    Returns
    -------
    JointResult
        ``animals[i]`` the cut of ``rects[i]`` (None: nothing found), the take-backs.

    Raises
    ------
    MaskError
        No box, or a box outside the photo.
    """
    image = grabcut_request.check_image(image)
    if not rects:
        raise MaskError("no box to cut: draw rectangles or find similar animals first")
    shape = image.shape[:2]
    boxes = [grabcut_request.check_rect(r, shape) for r in rects]
    order = sorted(range(len(boxes)), key=lambda i: boxes[i][0])
    herd = list(members)
    start: list[Member | None] = [None] * len(boxes)
    total = len(boxes) + 1
    kwargs = {"iterations": iterations, "max_side": max_side, "rng": rng}
    for done, i in enumerate(order):
        piece = _piece(herd_cut(image, boxes[i], members=herd, **kwargs))
        if piece is None:  # the cuts so far took it: cut as if they had not
            piece = _piece(herd_cut(image, boxes[i], members=herd, options=ALL_TOO, **kwargs))
        if piece is not None:
            herd.append(piece)
            start[i] = piece
        if progress is not None:
            progress(done + 1, total)
    result = joint_cut(image, boxes, members=members, free=free, start=start, iterations=2, rng=rng)
    if progress is not None:
        progress(total, total)
    return result


def cut_one(
    image: np.ndarray,
    rect: Sequence[float],
    *,
    members: Sequence[Member] = (),
    free: Sequence[int] = (),
    strokes: Sequence[Stroke] = (),
    iterations: int = 5,
    max_side: int = grabcut_work.DEFAULT_MAX_SIDE,
    progress: Progress | None = None,
    rng: RngLike = 0,
) -> tuple[grabcut_work.CutResult, JointResult | None]:
    """Cut one rectangle, taking its animal back from unlocked cuts (module docstring).

    A rectangle that accepted pixels fill entirely counts as empty, not as an error.

    Parameters
    ----------
    image : (H, W, 3) or (H, W, 4) uint8 ndarray
        The photo, RGB.
    rect : (x, y, w, h)
        The box, photo pixels.
    members, free
        As ``cut_all``.
    strokes : sequence of Stroke
        The cut's hint strokes.
    iterations, max_side, progress, rng
        As ``herd.herd_cut``.

    Returns
    -------
    tuple of (CutResult, JointResult or None)
        The herd cut and None; or, when unlocked members had taken the animal, the cut
        made as if they had not been cut (a refine continues from it, with ``ALL_TOO``)
        and the joint cut sharing out the pixels both claim.

    Raises
    ------
    MaskError
        As ``herd.herd_cut``, when no unlocked member overlaps the rectangle.
    """
    box = grabcut_request.check_rect(rect, grabcut_request.check_image(image).shape[:2])
    near = [i for i in free if boxes_overlap(members[i].bbox, box)]
    kwargs = {"strokes": strokes, "iterations": iterations, "max_side": max_side, "rng": rng}
    first = None
    try:
        if not near or _core_taken(members, near, box) <= TAKEN_CORE:
            first = herd_cut(image, rect, members=members, progress=progress, **kwargs)
    except MaskError:
        if not near:
            raise
    if first is not None and (not first.is_empty or not near):
        return first, None
    kwargs["iterations"] = min(iterations, grabcut_steps.RETRY_ITERATIONS)  # the joint cut follows
    again = herd_cut(
        image,
        first.state.rect if first is not None else box,
        members=members,
        options=ALL_TOO,
        **kwargs,
    )
    joint = joint_cut(
        image,
        [box],
        members=members,
        free=near,
        strokes=[strokes],
        start=[_piece(again)],
        iterations=2,
        max_side=max_side,
        rng=rng,
    )
    return again, joint

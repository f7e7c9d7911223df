"""From a cut to a snapshot: the herd of a view, the checks a cut gets, the new snapshot.

The cut panel's Accept and ``herdstudio cut --project`` / ``add`` / ``import`` share these
functions, so a snapshot made on the command line is the one the GUI would make:
``members_of`` gives the view's accepted cut-outs (the herd prior and the pixels a new cut
avoids), ``cut_flags`` what a user should look at (several pieces, the photo's border, much
smaller than the herd at that box size), ``new_snapshot`` the snapshot value with a fresh id.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import cv2
import numpy as np

from herdstudio.core.cut.cleanup import crop_to_mask
from herdstudio.core.cut.shape_prior import Member
from herdstudio.core.errors import MaskError
from herdstudio.core.project.model import Project, Snapshot

Box = tuple[int, int, int, int]

SMALL_SHARE = 0.5
"""A cut filling less than this share of the herd's median box fill is 'too small'."""
MIN_PIECE_SHARE = 0.02
"""Pieces under this share of the mask's area do not count as pieces for the flag."""
FLAG_TEXT = {
    "pieces": "in several pieces",
    "border": "touches the photo's border",
    "small": "much smaller than the herd's other cut-outs",
}
"""Flag -> the words the GUI's status line and the CLI print."""


def members_of(project: Project, view_id: str, *, exclude: Iterable[str] = ()) -> list[Member]:
    """The accepted cut-outs of a view (excluded ones too: they are still animals)."""
    skip = set(exclude)
    return [
        Member(s.mask, s.bbox)
        for s in project.snapshots_of(view_id)
        if s.id not in skip and s.mask.any()
    ]


def count_pieces(mask: np.ndarray) -> int:
    """8-connected pieces of at least ``MIN_PIECE_SHARE`` of the mask's area."""
    count, _, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    areas = stats[1:count, cv2.CC_STAT_AREA]
    return int((areas >= MIN_PIECE_SHARE * max(1, areas.sum())).sum())


def cut_flags(
    mask: np.ndarray,
    bbox: Box,
    image_shape: tuple[int, int],
    *,
    rect: Box | None = None,
    members: Sequence[Member] = (),
    herd_fill: float | None = None,
) -> tuple[str, ...]:
    """What to look at in a cut (keys of ``FLAG_TEXT``), in a fixed order.

    ``mask`` covers ``bbox`` (x, y, w, h); ``rect`` is the rectangle it was cut from (the
    box whose fill is compared with the herd's), default the bbox. ``herd_fill`` (the
    median share of their boxes the herd's cut-outs fill) may be given instead of
    ``members`` when it is already known.
    """
    flags = []
    if count_pieces(mask) > 1:
        flags.append("pieces")
    x, y, w, h = bbox
    height, width = image_shape
    if w and h and (x <= 0 or y <= 0 or x + w >= width or y + h >= height):
        flags.append("border")
    if herd_fill is None:
        fills = [m.mask.mean() for m in members if m.mask.size]
        herd_fill = float(np.median(fills)) if fills else None
    box = rect if rect is not None else bbox
    area = box[2] * box[3]
    if herd_fill is not None and area > 0 and mask.sum() / area < SMALL_SHARE * herd_fill:
        flags.append("small")
    return tuple(flags)


def describe_flags(flags: Iterable[str]) -> str:
    """The flags as words, e.g. 'in several pieces, touches the photo's border'."""
    return ", ".join(FLAG_TEXT[f] for f in flags)


def new_snapshot(
    project: Project, view_id: str, mask: np.ndarray, bbox: Box, *, name: str = ""
) -> Snapshot:
    """A new snapshot of ``view_id`` (fresh id) from a mask covering ``bbox``, cropped tight.

    Raises ``MaskError`` for an empty mask and for an unknown view.
    """
    if view_id not in project.views:
        known = ", ".join(project.views) or "none"
        raise MaskError(f"no view {view_id!r} in the project (views: {known})")
    mask, tight = crop_to_mask(np.asarray(mask, bool), offset=bbox[:2])
    if mask.size == 0:
        raise MaskError("the cut is empty: nothing to add as a snapshot")
    return Snapshot(id=project.new_id("s"), view=view_id, mask=mask, bbox=tight, name=name)


def looks_like_mask(image: np.ndarray) -> bool:
    """True for an image that is a mask rather than a photo: exactly two grey levels, or
    a varying alpha channel over an RGB of at most two colours.

    Judged on a grid of about 100 000 pixels (a photo shows many levels there).
    """
    image = np.asarray(image)
    step = max(1, int(np.sqrt(image.shape[0] * image.shape[1] / 100_000)))
    sample = image[::step, ::step]
    pixels = sample.reshape(-1, sample.shape[2]) if sample.ndim == 3 else sample.reshape(-1, 1)
    colours = np.unique(pixels[:, :3], axis=0)
    if len(colours) > 2:
        return False
    if pixels.shape[1] == 4 and len(np.unique(pixels[:, 3])) >= 2:
        return True  # the picture is in the alpha channel alone
    return len(colours) == 2 and bool((np.ptp(colours.astype(np.int16), axis=1) == 0).all())

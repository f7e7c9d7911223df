"""From a cut to a snapshot: the herd of a view, the checks a cut gets, the new snapshot.

The cut panel's Accept and ``herdstudio cut --project`` / ``add`` / ``import`` share these
functions, so a snapshot made on the command line is the one the GUI would make:
``members_of`` gives the view's accepted cut-outs (the herd prior and the pixels a new cut
avoids), ``cut_flags`` what a user should look at (several pieces, the photo's border, much
smaller than the herd at that box size), ``new_snapshot`` the snapshot value with a fresh id.

"Much smaller" compares fills: the share of its box a cut-out fills, the box being the
rectangle it was cut from (``Snapshot.cut_rect``) where known, else its own bbox -- for the
new cut and for the herd alike. ``snapshot_flags`` is the rule for a snapshot, and
``FlagMemo`` the same rule with the per-mask parts kept, for a list shown on every edit.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import cv2
import numpy as np

from herdstudio.core.cut.cleanup import crop_to_mask, mask_to_bbox
from herdstudio.core.cut.contours import MIN_PIECE_SHARE
from herdstudio.core.cut.shape_prior import Member
from herdstudio.core.errors import MaskError
from herdstudio.core.project.model import Project, Snapshot

Box = tuple[int, int, int, int]

SMALL_SHARE = 0.5
"""A cut filling less than this share of the herd's median fill is 'too small'."""
FLAG_TEXT = {
    "pieces": "in several pieces",
    "border": "touches the photo's border",
    "small": "much smaller than the herd's other cut-outs",
}
"""Flag -> the words the GUI's status line and the CLI print."""


def members_of(project: Project, view_id: str, *, exclude: Iterable[str] = ()) -> list[Member]:
    """The accepted cut-outs of a view (excluded ones too: they are still animals).

    Parameters
    ----------
    project : Project
    view_id : str
    exclude : iterable of str
        Snapshot ids to leave out (the one being edited again).

    Returns
    -------
    list of Member
        Each non-empty snapshot's bool mask and bbox, in the view's order.
    """
    skip = set(exclude)
    return [
        Member(s.mask, s.bbox)
        for s in project.snapshots_of(view_id)
        if s.id not in skip and s.mask.any()
    ]


def is_unlocked(snapshot: Snapshot) -> bool:
    """True for a cut a joint cut or a new animal's Accept may take pixels back from.

    Parameters
    ----------
    snapshot : Snapshot
        An accepted cut-out.

    Returns
    -------
    bool
        It was cut from a rectangle (``cut_rect``) and not corrected by hand
        (``by_hand``); masks from files, drawn or corrected by hand are locked.
    """
    return snapshot.cut_rect is not None and not snapshot.by_hand


def count_pieces(mask: np.ndarray) -> int:
    """8-connected pieces of at least ``MIN_PIECE_SHARE`` of the mask's area.

    Parameters
    ----------
    mask : (h, w) bool ndarray
        May be empty (0 pieces).

    Returns
    -------
    int
    """
    if not mask.size:
        return 0
    count, labels = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8)
    areas = np.bincount(labels.ravel(), minlength=count)[1:count]  # 3x faster than its stats
    return int((areas >= MIN_PIECE_SHARE * max(1, areas.sum())).sum())


def shape_flags(mask: np.ndarray, bbox: Box, image_shape: tuple[int, int]) -> tuple[str, ...]:
    """The flags a mask earns alone: ``"pieces"``, ``"border"`` (judged on its tight box).

    Parameters
    ----------
    mask : (h, w) bool ndarray
        The cut, covering ``bbox``.
    bbox : (x, y, w, h)
        Photo pixels.
    image_shape : (H, W)
        The photo's size.

    Returns
    -------
    tuple of str
        Keys of ``FLAG_TEXT``.
    """
    flags = []
    if count_pieces(mask) > 1:
        flags.append("pieces")
    tight = mask_to_bbox(mask, offset=bbox[:2])
    height, width = image_shape
    if tight is not None:
        x, y, w, h = tight
        if x <= 0 or y <= 0 or x + w >= width or y + h >= height:
            flags.append("border")
    return tuple(flags)


def box_fill(pixels: int, box: Box) -> float:
    """The share of ``box`` that ``pixels`` animal pixels fill.

    Parameters
    ----------
    pixels : int
    box : (x, y, w, h)

    Returns
    -------
    float
    """
    return pixels / max(1, box[2] * box[3])


def _box(snapshot: Snapshot) -> Box:
    """The box a snapshot's fill is measured in: its cut rectangle, else its bbox."""
    return snapshot.cut_rect or snapshot.bbox


def median_fill(fills: Iterable[float]) -> float | None:
    """The herd's fill: the median of its cut-outs' fills.

    Parameters
    ----------
    fills : iterable of float

    Returns
    -------
    float or None
        None for no cut-outs.
    """
    values = list(fills)
    return float(np.median(values)) if values else None


def cut_flags(
    mask: np.ndarray,
    bbox: Box,
    image_shape: tuple[int, int],
    *,
    rect: Box | None = None,
    herd_fill: float | None = None,
) -> tuple[str, ...]:
    """What to look at in a cut, in a fixed order.

    Parameters
    ----------
    mask : (h, w) bool ndarray
        The cut, covering ``bbox`` (x, y, w, h).
    bbox : (x, y, w, h)
    image_shape : (H, W)
    rect : (x, y, w, h), optional
        The rectangle it was cut from (default: the bbox), whose fill is compared with
        ``herd_fill``.
    herd_fill : float, optional
        ``median_fill`` of the other cut-outs' ``FlagMemo.fill`` (None: no "small").

    Returns
    -------
    tuple of str
        Keys of ``FLAG_TEXT``.
    """
    fill = box_fill(int(np.count_nonzero(mask)), rect or bbox)
    return _with_small(shape_flags(mask, bbox, image_shape), fill, herd_fill)


def _with_small(flags: tuple[str, ...], fill: float, herd_fill: float | None) -> tuple[str, ...]:
    """``flags`` plus ``"small"`` when ``fill`` is under ``SMALL_SHARE`` of the herd's."""
    small = herd_fill is not None and fill < SMALL_SHARE * herd_fill
    return flags + (("small",) if small else ())


def snapshot_flags(
    snapshot: Snapshot, image_shape: tuple[int, int], others: Iterable[Snapshot]
) -> tuple[str, ...]:
    """A snapshot's flags, the herd being ``others`` (the snapshot itself is skipped).

    The rule the snapshot list, the cut panel's status line and the CLI all apply (a
    ``FlagMemo`` keeps its per-mask parts for a list shown on every edit).

    Parameters
    ----------
    snapshot : Snapshot
    image_shape : (H, W)
    others : iterable of Snapshot

    Returns
    -------
    tuple of str
        Keys of ``FLAG_TEXT``.
    """
    return FlagMemo().flags_of(snapshot, image_shape, others)


class FlagMemo:
    """``snapshot_flags`` with the per-mask parts kept, for a list refreshed on every edit.

    The pixel count and the shape flags (pieces and border) are kept per snapshot id and
    checked against the mask array's identity, so a refresh only looks at masks that
    changed.

    Attributes
    ----------
    None public; ``forget`` drops what is kept for deleted snapshots.
    """

    def __init__(self) -> None:
        self._pixels: dict[str, tuple[np.ndarray, int]] = {}
        self._shapes: dict[str, tuple[np.ndarray, Box, tuple[int, int], tuple[str, ...]]] = {}
        self._by_mask: dict[tuple, tuple[np.ndarray, tuple[str, ...]]] = {}

    def forget(self, keep: Iterable[str]) -> None:
        """Drop what is kept for snapshots not in ``keep`` (deleted ones)."""
        keep = set(keep)
        for memo in (self._pixels, self._shapes):
            for gone in set(memo) - keep:
                del memo[gone]
        self._by_mask.clear()  # it only saves work within one refresh

    def fill(self, snapshot: Snapshot) -> float:
        """The share of its cut rectangle (else its bbox) a snapshot's mask fills."""
        known = self._pixels.get(snapshot.id)
        if known is None or known[0] is not snapshot.mask:
            known = (snapshot.mask, int(np.count_nonzero(snapshot.mask)))
            self._pixels[snapshot.id] = known
        return box_fill(known[1], _box(snapshot))

    def herd_fill(self, herd: Iterable[Snapshot]) -> float | None:
        """``median_fill`` of the snapshots of ``herd`` that hold an animal."""
        return median_fill(f for f in (self.fill(s) for s in herd) if f > 0)

    def flags_of(
        self, snapshot: Snapshot, image_shape: tuple[int, int], others: Iterable[Snapshot]
    ) -> tuple[str, ...]:
        """``snapshot_flags``: the snapshot against the herd of ``others`` (itself skipped)."""
        s = snapshot
        herd_fill = self.herd_fill(o for o in others if o.id != s.id)
        return _with_small(self._shape_flags(s, image_shape), self.fill(s), herd_fill)

    def flags(
        self, snapshots: Sequence[Snapshot], image_shape: tuple[int, int]
    ) -> dict[str, tuple[str, ...]]:
        """Each snapshot's ``snapshot_flags``, the herd being the others of ``snapshots``.

        The herd's fills are sorted once, and each snapshot's herd median (without itself)
        read off them, so a view of N snapshots costs O(N log N), not O(N^2).
        """
        fills = {s.id: self.fill(s) for s in snapshots}
        herd = np.sort(np.array([f for f in fills.values() if f > 0], float))
        out = {}
        for s in snapshots:
            shape = self._shape_flags(s, image_shape)
            out[s.id] = _with_small(shape, fills[s.id], _median_without(herd, fills[s.id]))
        return out

    def _shape_flags(self, s: Snapshot, image_shape: tuple[int, int]) -> tuple[str, ...]:
        """``shape_flags`` kept per snapshot, and shared by snapshots of one mask array
        (a project's snapshots naming one file share it) at the same place."""
        known = self._shapes.get(s.id)
        if known is None or known[0] is not s.mask or known[1:3] != (s.bbox, image_shape):
            key = (id(s.mask), s.bbox, image_shape)
            shared = self._by_mask.get(key)
            if shared is None or shared[0] is not s.mask:
                shared = self._by_mask[key] = (s.mask, shape_flags(s.mask, s.bbox, image_shape))
            known = (s.mask, s.bbox, image_shape, shared[1])
            self._shapes[s.id] = known
        return known[3]


def _median_without(herd: np.ndarray, fill: float) -> float | None:
    """The median of sorted ``herd`` with one ``fill`` taken out (when it holds it)."""
    i = int(np.searchsorted(herd, fill))
    if fill <= 0 or i >= len(herd) or herd[i] != fill:
        return median_fill(herd)
    n = len(herd) - 1
    if n == 0:
        return None

    def rest(k: int) -> float:  # the k-th value of the herd without index i
        return float(herd[k] if k < i else herd[k + 1])

    return rest(n // 2) if n % 2 else 0.5 * (rest(n // 2 - 1) + rest(n // 2))


def describe_flags(flags: Iterable[str]) -> str:
    """The flags as words, e.g. 'in several pieces, touches the photo's border'.

    Parameters
    ----------
    flags : iterable of str
        Keys of ``FLAG_TEXT``.

    Returns
    -------
    str
    """
    return ", ".join(FLAG_TEXT[f] for f in flags)


def new_snapshot(
    project: Project,
    view_id: str,
    mask: np.ndarray,
    bbox: Box,
    *,
    name: str = "",
    cut_rect: Box | None = None,
    by_hand: bool = False,
) -> Snapshot:
    """A new snapshot of ``view_id`` (fresh id) from a mask covering ``bbox``, cropped tight;
    ``cut_rect`` is the rectangle it was cut from (None for a mask made elsewhere),
    ``by_hand`` whether the user corrected it by hand (it is then locked).

    Parameters
    ----------
    project : Project
    view_id : str
    mask : (h, w) bool ndarray
        Covering ``bbox``.
    bbox : (x, y, w, h)
    name : str
    cut_rect : (x, y, w, h), optional
    by_hand : bool

    Returns
    -------
    Snapshot

    Raises
    ------
    MaskError
        An empty mask, or an unknown view.
    """
    if view_id not in project.views:
        known = ", ".join(project.views) or "none"
        raise MaskError(f"no view {view_id!r} in the project (views: {known})")
    mask, tight = crop_to_mask(np.asarray(mask, bool), offset=bbox[:2])
    if mask.size == 0:
        raise MaskError("the cut is empty: nothing to add as a snapshot")
    snapshot_id = project.new_id("s")
    return Snapshot(
        snapshot_id, view_id, mask, tight, name=name, cut_rect=cut_rect, by_hand=by_hand
    )


def looks_like_mask(image: np.ndarray) -> bool:
    """True for an image that is a mask rather than a photo: exactly two grey levels, or
    a varying alpha channel over an RGB of at most two colours.

    Judged on a grid of about 100 000 pixels (a photo shows many levels there).

    Parameters
    ----------
    image : (H, W) or (H, W, C) uint8 ndarray

    Returns
    -------
    bool
    """
    image = np.asarray(image)
    step = max(1, int(np.sqrt(image.shape[0] * image.shape[1] / 100_000)))
    sample = image[::step, ::step]
    pixels = sample.reshape(-1, sample.shape[2]) if sample.ndim == 3 else sample.reshape(-1, 1)
    colors = np.unique(pixels[:, :3], axis=0)
    if len(colors) > 2:
        return False
    if pixels.shape[1] == 4 and len(np.unique(pixels[:, 3])) >= 2:
        return True  # the picture is in the alpha channel alone
    return len(colors) == 2 and bool((np.ptp(colors.astype(np.int16), axis=1) == 0).all())

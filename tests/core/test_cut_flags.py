"""The one flag rule: a cut-out's fill is measured in the rectangle it was cut from (its
bbox when there is none), the herd's the same way; the memo gives the same flags."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from herdstudio.core.cut.accept import FlagMemo, cut_flags, snapshot_flags
from herdstudio.core.project.model import Snapshot

SHAPE = (200, 300)


def square(sid: str, x: int, size: int, rect_margin: int | None) -> Snapshot:
    """A full square animal at (x, 50), cut from its box grown by ``rect_margin``."""
    rect = None
    if rect_margin is not None:
        m = rect_margin
        rect = (x - m, 50 - m, size + 2 * m, size + 2 * m)
    return Snapshot(sid, "side", np.ones((size, size), bool), (x, 50, size, size), cut_rect=rect)


def sparse(sid: str, rect: tuple[int, int, int, int] | None) -> Snapshot:
    """A 20x20 animal filling 49 % of its bbox (thin legs under a thin back)."""
    mask = np.zeros((20, 20), bool)
    mask[:3] = True
    mask[3:, ::5] = mask[3:, 1::5] = True
    return Snapshot(sid, "side", mask, (200, 60, 20, 20), cut_rect=rect)


def test_the_herd_is_measured_in_its_rectangles_as_the_new_cut_is():
    herd = [square("a", 20, 20, 10), square("b", 80, 20, 10)]  # fill 400 / 1600 = 0.25
    thin = sparse("c", (196, 56, 28, 28))
    assert thin.mask.mean() < 0.5  # judged in tight boxes (the herd's: 1.0) it is "small"
    assert snapshot_flags(thin, SHAPE, [*herd, thin]) == ()  # 0.25 of its rect, as the herd
    assert snapshot_flags(replace(thin, cut_rect=(180, 40, 60, 60)), SHAPE, herd) == ("small",)
    # masks from files have no rectangle: their bbox serves, for them and for the herd
    tight = [square("a", 20, 20, None), square("b", 80, 20, None)]
    assert snapshot_flags(replace(thin, cut_rect=None), SHAPE, tight) == ("small",)
    # a draft (not a snapshot yet) is judged by the same numbers
    herd_fill = FlagMemo().herd_fill(herd)
    assert herd_fill == 0.25
    assert cut_flags(thin.mask, thin.bbox, SHAPE, rect=thin.cut_rect, herd_fill=herd_fill) == ()


def test_the_memo_gives_snapshot_flags_and_follows_new_masks():
    snapshots = [
        square("a", 20, 20, 10),
        square("b", 0, 30, 4),  # touches the photo's border
        sparse("c", (180, 40, 60, 60)),
        Snapshot("d", "side", np.zeros((5, 5), bool), (150, 150, 5, 5)),  # empty: not in the herd
    ]
    memo = FlagMemo()
    flags = memo.flags(snapshots, SHAPE)
    assert flags == {s.id: snapshot_flags(s, SHAPE, snapshots) for s in snapshots}
    assert flags["b"] == ("border",) and flags["c"] == ("small",) and flags["d"] == ("small",)
    assert flags["a"] == ()
    pieces = np.ones((20, 20), bool)
    pieces[:, 8:12] = False
    snapshots[0] = replace(snapshots[0], mask=pieces)
    assert memo.flags(snapshots, SHAPE)["a"] == ("pieces",)  # the new mask is looked at
    memo.forget(["a"])
    assert memo.flags(snapshots[:1], SHAPE) == {"a": ("pieces",)}  # alone: no herd

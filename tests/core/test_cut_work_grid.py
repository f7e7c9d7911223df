"""The 24 MP shortcuts of cutting: ``initial.shrink`` (area averaging over a sample),
``Work.on_grid`` (accepted masks on the working grid without a photo-sized canvas) and
``together.cut_one`` going straight to the retake when unlocked cuts hold the box's centre."""

from __future__ import annotations

import cv2
import numpy as np
from factories.herd_synth import CALF_RECT, LEFT_RECT, two_touching

from herdstudio.core.cut import grabcut_work, herd, together
from herdstudio.core.cut.initial import shrink


def test_shrink_is_area_averaging_and_close_to_it_from_far_larger_images():
    rng = np.random.default_rng(0)
    small = rng.integers(0, 255, (10, 15, 3), np.uint8)  # detail coarser than the output
    image = cv2.resize(small, (600, 400), interpolation=cv2.INTER_CUBIC)
    near = cv2.resize(image, (200, 150), interpolation=cv2.INTER_AREA)
    assert np.array_equal(shrink(image, (200, 150)), near)  # under 8x: exactly INTER_AREA
    far = cv2.resize(image, (30, 20), interpolation=cv2.INTER_AREA).astype(int)
    assert np.abs(shrink(image, (30, 20)).astype(int) - far).mean() < 3


def test_on_grid_equals_the_photo_canvas_resampled():
    image, truth = two_touching()
    work = grabcut_work.Work.of(image, (10, 20, 250, 150), 100)
    pieces = []
    for label in (1, 2):
        ys, xs = np.nonzero(truth == label)
        x, y = xs.min(), ys.min()
        mask = (truth == label)[y : ys.max() + 1, x : xs.max() + 1]
        pieces.append((mask, (int(x), int(y), mask.shape[1], mask.shape[0])))
    canvas = (truth > 0)[20:150, 10:250].astype(np.uint8) * 255
    h, w = work.pixels.shape[:2]
    expected = cv2.resize(canvas, (w, h), interpolation=cv2.INTER_AREA) > 127
    assert np.array_equal(work.on_grid(pieces), expected)


def test_a_box_whose_centre_an_unlocked_cut_holds_skips_the_cut_that_finds_nothing(monkeypatch):
    image, truth = two_touching()
    cow = herd.herd_cut(image, LEFT_RECT)  # it takes the calf too
    members = [herd.Member(cow.mask, cow.bbox)]
    calls = []
    real = together.herd_cut

    def counting(*args, **kwargs):
        calls.append(kwargs.get("options", herd.HerdOptions()))
        return real(*args, **kwargs)

    monkeypatch.setattr(together, "herd_cut", counting)
    first, joint = together.cut_one(image, CALF_RECT, members=members, free=[0])
    assert calls == [together.ALL_TOO]  # straight to the cut that may take its pixels
    calf = joint.animals[0]
    mask = np.zeros(truth.shape, bool)
    x, y, w, h = calf.bbox
    mask[y : y + h, x : x + w] = calf.mask
    assert (mask & (truth == 2)).sum() / (mask | (truth == 2)).sum() > 0.9
    calls.clear()
    together.cut_one(image, CALF_RECT, members=members, free=[])  # locked: an ordinary cut
    assert calls == [herd.HerdOptions()]

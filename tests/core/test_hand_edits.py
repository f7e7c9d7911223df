"""core.cut.hand_edits: brush, eraser and polygon corrections of a cut, without Qt."""

from __future__ import annotations

import numpy as np

from herdstudio.core.cut.cleanup import crop_to_mask
from herdstudio.core.cut.hand_edits import apply_edit, clip_box
from herdstudio.core.cut.strokes import Stroke

SIZE = (100, 80)  # the photo's (W, H)


def _cut() -> tuple[np.ndarray, tuple[int, int, int, int]]:
    return np.ones((10, 10), bool), (20, 20, 10, 10)


def test_a_brush_stroke_outside_the_box_grows_it():
    mask, bbox = _cut()
    stroke = Stroke(np.array([[40.0, 25.0], [45.0, 25.0]]), 2.0, "fg")
    grown, box = apply_edit(mask, bbox, ("stroke", stroke), SIZE)
    assert box == (20, 20, 27, 10)
    assert grown.shape == (10, 27) and grown[:, :10].all()  # the old cut is kept in place
    assert grown[5, 45 - 20] and not grown[0, 15]


def test_an_eraser_stroke_removes_and_a_polygon_cut_away_too():
    mask, bbox = _cut()
    eraser = Stroke(np.array([[25.0, 25.0]]), 1.5, "bg")
    erased, box = apply_edit(mask, bbox, ("stroke", eraser), SIZE)
    assert box == bbox and not erased[5, 5] and erased.sum() < 100
    square = np.array([[20, 20], [24, 20], [24, 24], [20, 24]], float)
    cut, box = apply_edit(mask, bbox, ("polygon", (square, True)), SIZE)
    assert box == bbox and int(cut.sum()) == 100 - 25


def test_edits_are_clipped_to_the_photo_and_start_from_nothing():
    stroke = Stroke(np.array([[98.0, 78.0]]), 5.0, "fg")
    mask, box = apply_edit(None, None, ("stroke", stroke), SIZE)
    assert box == (93, 73, 7, 7) and mask.shape == (7, 7) and mask.any()
    assert clip_box(-3.2, -1, 20.5, 90, *SIZE) == (0, 0, 21, 80)
    assert clip_box(120, 10, 130, 20, *SIZE)[2] == 0


def test_accepting_crops_to_the_painted_pixels():
    mask = np.zeros((10, 27), bool)
    mask[2:5, 20:25] = True
    cropped, box = crop_to_mask(mask, offset=(20, 20))
    assert box == (40, 22, 5, 3) and cropped.all()


def test_a_stroke_entirely_off_the_photo_leaves_the_box_alone():
    mask = np.ones((5, 5), bool)
    stroke = Stroke(np.array([[200.0, 50.0]]), 3.0, "fg")
    new, box = apply_edit(mask, (10, 10, 5, 5), ("stroke", stroke), (100, 100))
    assert box == (10, 10, 5, 5) and new.shape == (5, 5) and new.all()

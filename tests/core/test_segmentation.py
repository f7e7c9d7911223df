"""GrabCut cutting (segmentation), brush/lasso helpers (strokes) and clean-up (mask_cleanup)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from herdstudio.core.cut import segmentation as seg
from herdstudio.core.cut.cleanup import crop_to_mask, drop_small_pieces, fill_small_holes
from herdstudio.core.errors import Cancelled, ImageError, MaskError


def animal_photo(rng, size=(160, 120), scale=1):
    """A brown 'animal' (body + head + two legs) on green textured grass, and its mask."""
    width, height = size
    truth = np.zeros((height, width), np.uint8)
    cv2.ellipse(truth, (width // 2, height // 2), (width // 4, height // 6), 0, 0, 360, 1, -1)
    cv2.circle(truth, (width // 4, height // 3), height // 10, 1, -1)
    for x in (width * 2 // 5, width * 3 // 5):
        cv2.rectangle(truth, (x, height // 2), (x + width // 40, height * 3 // 4), 1, -1)
    grass = rng.normal((70, 140, 60), 18, (height, width, 3))
    fur = rng.normal((140, 90, 50), 12, (height, width, 3))
    image = np.where(truth[..., None] == 1, fur, grass)
    image = np.clip(cv2.GaussianBlur(image, (0, 0), 0.7), 0, 255).astype(np.uint8)
    if scale > 1:
        image = cv2.resize(image, (width * scale, height * scale), interpolation=cv2.INTER_CUBIC)
        truth = cv2.resize(truth, (width * scale, height * scale), interpolation=cv2.INTER_NEAREST)
    return image, truth.astype(bool)


def iou(a, b):
    return (a & b).sum() / (a | b).sum()


RECT = (28, 25, 106, 72)  # around the animal of a 160x120 animal_photo, with a margin


@pytest.fixture
def photo(rng):
    return animal_photo(rng)


def test_rectangle_alone_cuts_the_animal(photo):
    image, truth = photo
    result = seg.grabcut(image, RECT)
    x, y, w, h = result.bbox
    assert result.mask.dtype == bool and result.mask.shape == (h, w)
    assert (
        RECT[0] <= x and x + w <= RECT[0] + RECT[2] and RECT[1] <= y and y + h <= RECT[1] + RECT[3]
    )
    assert iou(result.full_mask(), truth) > 0.95


def test_same_input_same_mask_and_alpha_is_ignored(photo):
    image, _ = photo
    first = seg.grabcut(image, RECT)
    rgba = np.dstack([image, np.zeros(image.shape[:2], np.uint8)])
    again = seg.grabcut(rgba, RECT)
    assert first.bbox == again.bbox and np.array_equal(first.mask, again.mask)


def test_large_photo_works_at_capped_resolution_with_full_resolution_edges(rng):
    image, truth = animal_photo(rng, scale=10)  # 1600 x 1200
    rect = tuple(v * 10 for v in RECT)
    result = seg.grabcut(image, rect, max_side=200)
    assert max(result.state.pixels.shape[:2]) <= 200
    full = result.full_mask()
    assert full.shape == truth.shape
    # boundary error well under one working pixel (about 6 photo pixels here)
    wrong = full ^ truth
    edge = cv2.morphologyEx(truth.astype(np.uint8), cv2.MORPH_GRADIENT, np.ones((3, 3))) > 0
    assert wrong.sum() < 1.5 * edge.sum()
    assert iou(full, truth) > 0.97


def test_strokes_add_and_remove(photo):
    image, truth = photo
    # a sure-background stroke over the head removes it; sure foreground adds grass
    head = seg.Stroke(np.array([[40.5, 40.5]]), 9, "bg")
    grass = seg.Stroke(np.array([[60.0, 92.0], [100.0, 92.0]]), 3, "fg")
    result = seg.grabcut(image, RECT, strokes=[head, grass])
    full = result.full_mask()
    assert not full[36:45, 36:45].any()
    assert full[92, 62:98].all()


def test_refine_reuses_the_previous_state(photo):
    image, _ = photo
    first = seg.grabcut(image, RECT)
    stroke = seg.Stroke(np.array([[40.5, 40.5]]), 9, "bg")
    refined = seg.grabcut(image, RECT, strokes=[stroke], previous=first)
    assert refined.state.pixels is first.state.pixels  # refined, not started afresh
    assert refined.state.strokes == (stroke,)
    assert not refined.full_mask()[36:45, 36:45].any()
    # the same strokes again (as the GUI passes them) only iterate further
    again = seg.grabcut(image, RECT, strokes=[stroke], previous=refined)
    assert again.state.pixels is first.state.pixels


def test_refine_starts_afresh_when_previous_does_not_fit(photo):
    image, _ = photo
    first = seg.grabcut(image, RECT, strokes=[seg.Stroke(np.array([[40.0, 40.0]]), 3, "bg")])
    other_rect = seg.grabcut(image, (20, 20, 120, 80), previous=first)
    assert other_rect.state.pixels is not first.state.pixels
    stroke_dropped = seg.grabcut(image, RECT, previous=first)
    assert stroke_dropped.state.pixels is not first.state.pixels
    assert stroke_dropped.state.strokes == ()


def test_foreground_stroke_outside_the_rectangle_grows_it(photo):
    image, _ = photo
    stroke = seg.Stroke(np.array([[150.0, 110.0]]), 4, "fg")
    result = seg.grabcut(image, RECT, strokes=[stroke])
    x, y, w, h = result.state.rect
    assert x + w >= 154 and y + h >= 114
    assert result.full_mask()[110, 150]


def wipe(rect):
    x, y, w, h = rect
    return seg.Stroke(np.array([[x, y + h / 2], [x + w, y + h / 2]]), h, "bg")


def test_erasing_everything_says_what_to_do(photo):
    image, _ = photo
    first = seg.grabcut(image, RECT)
    with pytest.raises(MaskError, match="nothing inside the rectangle can be foreground"):
        seg.grabcut(image, RECT, strokes=[wipe(RECT)], previous=first)
    with pytest.raises(MaskError, match="nothing inside the rectangle can be foreground"):
        seg.grabcut(image, RECT, strokes=[wipe(RECT)])


def finds_nothing(image, labels, rect, bgd, fgd, iterations, mode):
    """A stand-in for cv2.grabCut whose iterations turn every probable pixel to background."""
    if mode == cv2.GC_EVAL:
        labels[labels == cv2.GC_PR_FGD] = cv2.GC_PR_BGD


def test_a_proposal_that_finds_nothing_retries_from_a_core(photo, monkeypatch):
    image, _ = photo
    monkeypatch.setattr(cv2, "grabCut", finds_nothing)
    calls = []
    result = seg.grabcut(image, RECT, iterations=2, progress=lambda d, t: calls.append((d, t)))
    x, y, w, h = result.bbox  # the sure-foreground core, centred in the rectangle
    assert abs((x + w / 2) - (RECT[0] + RECT[2] / 2)) < 2 and 0 < w < RECT[2] / 3
    assert calls[-1] == (5, 5)


def test_a_refine_that_finds_nothing_is_an_empty_result(photo, monkeypatch):
    image, _ = photo
    first = seg.grabcut(image, RECT)
    monkeypatch.setattr(cv2, "grabCut", finds_nothing)
    # a refine changes labels only near its strokes: this one reaches the whole crop
    path = np.array([[0.0, 40.0], [160.0, 40.0], [160.0, 80.0], [0.0, 80.0]])
    stroke = seg.Stroke(path, 2, "probable_bg")
    empty = seg.grabcut(image, RECT, strokes=[stroke], previous=first)
    assert empty.is_empty and empty.mask.shape == (0, 0) and empty.bbox[2:] == (0, 0)
    assert not empty.full_mask().any() and empty.full_mask().shape == image.shape[:2]
    assert empty.state.strokes == (stroke,)


def test_progress_is_reported_and_cancel_propagates(photo):
    image, _ = photo
    calls = []
    seg.grabcut(image, RECT, iterations=3, progress=lambda done, total: calls.append((done, total)))
    assert [done for done, _ in calls] == [1, 2, 3, 4] and calls[-1] == (4, 4)

    def cancel(done, total):
        if done == 2:
            raise Cancelled("stopped")

    with pytest.raises(Cancelled):
        seg.grabcut(image, RECT, progress=cancel)


@pytest.mark.parametrize(
    ("rect", "message"),
    [
        ((10, 10, 0, 20), "is empty"),
        ((500, 10, 20, 20), "lies outside the 160x120 photo"),
        ((-50, -50, 30, 30), "lies outside"),
        ((10, 10, 2, 40), "too small"),
        ((1, 2, 3), "four numbers"),
    ],
)
def test_bad_rectangles_say_what_is_wrong(photo, rect, message):
    with pytest.raises(MaskError, match=message):
        seg.grabcut(photo[0], rect)


def test_rectangle_partly_outside_is_clipped(photo):
    image, truth = photo
    result = seg.grabcut(image, (-40, -40, 40 + 134, 40 + 97))
    assert result.state.rect == (0, 0, 134, 97)
    assert iou(result.full_mask(), truth) > 0.9


def test_bad_images_and_strokes_are_refused(photo):
    image, _ = photo
    with pytest.raises(ImageError, match="8-bit RGB"):
        seg.grabcut(image.astype(np.float32), RECT)
    with pytest.raises(ImageError, match="8-bit RGB"):
        seg.grabcut(image[..., 0], RECT)
    with pytest.raises(MaskError, match="label"):
        seg.Stroke(np.array([[1.0, 2.0]]), 3, "foreground")
    with pytest.raises(MaskError, match="radius"):
        seg.Stroke(np.array([[1.0, 2.0]]), 0, "fg")
    with pytest.raises(MaskError, match="finite"):
        seg.Stroke(np.array([[np.nan, 2.0]]), 1, "fg")


# -- brush, eraser, lasso --------------------------------------------------------------


def test_brush_disc_and_swept_path():
    blank = np.zeros((40, 60), bool)
    disc = seg.paint_strokes(blank, [seg.Stroke(np.array([[20.0, 20.0]]), 5, "fg")])
    assert abs(disc.sum() - np.pi * 25) < 12
    assert disc[19, 19] and disc[15, 19] and not disc[13, 19]  # pixel centre (19.5, 15.5)
    path = seg.paint_strokes(blank, [seg.Stroke(np.array([[10.0, 20.0], [50.0, 20.0]]), 3, "fg")])
    assert path[17:23, 10:50].all() and not path[20, 55] and not path[24, 30]
    assert not blank.any()  # the input is not changed


def test_eraser_removes_and_offset_places_strokes():
    full = np.ones((20, 20), bool)
    erased = seg.paint_strokes(
        full, [seg.Stroke(np.array([[110.0, 210.0]]), 3, "bg")], offset=(100, 200)
    )
    assert not erased[10, 10] and erased[0, 0] and erased[10, 16]
    probable = seg.paint_strokes(full, [seg.Stroke(np.array([[5.0, 5.0]]), 2, "probable_bg")])
    assert not probable[4, 4]


def test_paint_labels_at_a_working_scale():
    labels = np.full((10, 10), 3, np.uint8)
    painted = seg.paint_labels(
        labels, [seg.Stroke(np.array([[40.0, 40.0]]), 4, "bg")], offset=(20, 20), scale=0.25
    )
    assert painted[5, 5] == cv2.GC_BGD and painted[0, 0] == 3 and labels[5, 5] == 3


def test_polygon_mask_fills_inside_and_outline():
    centres = np.array([[2.5, 2.5], [7.5, 2.5], [7.5, 5.5], [2.5, 5.5]])
    square = seg.polygon_mask(centres, (10, 12))
    assert square.shape == (10, 12)
    assert square[2:6, 2:8].all() and square.sum() == 24
    shifted = seg.polygon_mask(
        np.array([[12, 12], [18, 12], [18, 16]], float), (10, 10), offset=(10, 10)
    )
    assert shifted[5, 6] and not shifted[0, 0]
    assert not seg.polygon_mask(np.array([[1, 1], [5, 5]], float), (8, 8)).any()


# -- clean-up and boxes ------------------------------------------------------------------


def test_clean_mask_drops_specks_keeps_big_pieces_and_fills_pinholes():
    mask = np.zeros((100, 100), bool)
    mask[10:60, 10:60] = True  # 2500 px
    mask[70:90, 70:90] = True  # 400 px: 16% of the largest -> stays
    mask[5, 90] = True  # a speck -> goes
    mask[30, 30] = False  # a pinhole -> filled
    mask[20:35, 40:55] = False  # a 225 px hole (9% of the area) -> stays open
    cleaned = seg.clean_mask(mask)
    assert cleaned[75, 75] and not cleaned[5, 90] and cleaned[30, 30] and not cleaned[25, 45]


def test_clean_mask_respects_sure_strokes():
    mask = np.zeros((50, 50), bool)
    mask[5:45, 5:30] = True
    mask[40, 45] = True
    mask[20, 20] = False
    sure_fg = np.zeros_like(mask)
    sure_fg[40, 45] = True
    sure_bg = np.zeros_like(mask)
    sure_bg[20, 20] = True
    cleaned = seg.clean_mask(mask, sure_fg=sure_fg, sure_bg=sure_bg)
    assert cleaned[40, 45] and not cleaned[20, 20]


def test_piece_and_hole_helpers_on_trivial_masks():
    empty = np.zeros((5, 5), bool)
    assert not drop_small_pieces(empty).any() and not fill_small_holes(empty).any()
    ring = np.ones((5, 5), bool)
    ring[2, 2] = False
    assert fill_small_holes(ring, max_hole_fraction=0.1).all()
    assert not fill_small_holes(ring, max_hole_fraction=0.01)[2, 2]


def test_mask_to_bbox_and_crop():
    mask = np.zeros((30, 40), bool)
    mask[5:10, 20:32] = True
    assert seg.mask_to_bbox(mask) == (20, 5, 12, 5)
    assert seg.mask_to_bbox(mask, offset=(100, 200)) == (120, 205, 12, 5)
    assert seg.mask_to_bbox(np.zeros((3, 3), bool)) is None
    cropped, bbox = crop_to_mask(mask, offset=(1, 2))
    assert bbox == (21, 7, 12, 5) and cropped.shape == (5, 12) and cropped.all()
    nothing, box = crop_to_mask(np.zeros((3, 3), bool), offset=(4, 5))
    assert nothing.shape == (0, 0) and box == (4, 5, 0, 0)


# -- real photo --------------------------------------------------------------------------


def test_llama_of_the_grabcut_benchmark(shared_data):
    from herdstudio.core.project.disk.imageio import load_image

    folder = shared_data / "grabcut-benchmark"
    image = load_image(folder / "images" / "llama.jpg")
    truth = cv2.imread(str(folder / "ground-truth" / "llama.png"), cv2.IMREAD_GRAYSCALE)
    x0, y0, x1, y1 = (int(v) for v in (folder / "bboxes" / "llama.txt").read_text().split())
    result = seg.grabcut(image, (x0, y0, x1 - x0, y1 - y0))
    scored = truth != 128
    assert iou(result.full_mask()[scored], (truth > 128)[scored]) > 0.9


def scribble_strokes(marks):
    """A scribble image (1 = fg, 2 = bg) as strokes, one per horizontal run of pixels."""
    strokes = []
    for value, label in ((2, "bg"), (1, "fg")):
        hit = np.pad(marks == value, ((0, 0), (1, 1)))
        for row in np.flatnonzero(hit.any(axis=1)):
            edges = np.flatnonzero(np.diff(hit[row].astype(np.int8)))
            for start, stop in zip(edges[::2], edges[1::2], strict=True):
                points = [[start + 0.5, row + 0.5], [stop - 0.5, row + 0.5]]
                strokes.append(seg.Stroke(np.array(points), 0.5, label))
    return strokes


def test_benchmark_scribbles_refine_the_bush(shared_data):
    from PIL import Image

    from herdstudio.core.project.disk.imageio import load_image

    folder = shared_data / "grabcut-benchmark"
    image = load_image(folder / "images" / "bush.jpg")
    truth = cv2.imread(str(folder / "ground-truth" / "bush.png"), cv2.IMREAD_GRAYSCALE)
    marks = np.asarray(Image.open(folder / "scribbles-set-2" / "bush-anno.png"))
    x0, y0, x1, y1 = (int(v) for v in (folder / "bboxes" / "bush.txt").read_text().split())
    rect = (x0, y0, x1 - x0, y1 - y0)
    scored = truth != 128
    proposal = seg.grabcut(image, rect)
    refined = seg.grabcut(image, rect, strokes=scribble_strokes(marks), previous=proposal)
    assert refined.state.pixels is proposal.state.pixels
    before = iou(proposal.full_mask()[scored], (truth > 128)[scored])
    after = iou(refined.full_mask()[scored], (truth > 128)[scored])
    assert after > before + 0.03 and after > 0.9
    full = refined.full_mask()
    assert full[marks == 1].all() and not full[marks == 2].any()  # sure strokes are obeyed

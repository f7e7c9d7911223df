"""Herd-aware cutting on a synthetic herd: better than cutting each animal alone, and
never taking an accepted animal's pixels unless a stroke says so."""

from __future__ import annotations

import numpy as np
import pytest
from factories.herd_synth import herd_photo

from herdstudio.core.cut import herd
from herdstudio.core.cut.accept import cut_flags, looks_like_mask
from herdstudio.core.cut.segmentation import Stroke, grabcut


def iou(a, b):
    return (a & b).sum() / (a | b).sum()


def cut_left_to_right(image, animals):
    """Each animal cut herd-aware and accepted as cut (no correction), left to right."""
    members, scores, results = [], [], []
    for rect, truth in animals:
        result = herd.herd_cut(image, rect, members=members)
        scores.append(iou(result.full_mask(), truth))
        results.append(result)
        members.append(herd.Member(result.mask, result.bbox))
    return scores, results


@pytest.mark.slow
def test_herd_aware_beats_per_animal_on_a_synthetic_herd():
    herd_scores, alone_scores = [], []
    for seed in range(3):
        image, animals = herd_photo(np.random.default_rng(seed))
        herd_scores += cut_left_to_right(image, animals)[0]
        alone_scores += [iou(grabcut(image, r).full_mask(), t) for r, t in animals]
    assert np.mean(herd_scores) > np.mean(alone_scores)


def test_a_later_cut_never_takes_accepted_pixels_unless_a_stroke_says_so():
    image, animals = herd_photo(np.random.default_rng(0), count=3)
    _, results = cut_left_to_right(image, animals)
    accepted = [herd.Member(r.mask, r.bbox) for r in results[:2]]
    taken = results[0].full_mask() | results[1].full_mask()
    grown = (animals[1][0][0] - 40, 20, animals[1][0][2] + 80, 130)  # over both neighbours
    result = herd.herd_cut(image, grown, members=accepted)
    assert not (result.full_mask() & taken).any()
    ys, xs = np.nonzero(results[0].full_mask())
    point = np.array([[xs[len(xs) // 2] + 0.5, ys[len(ys) // 2] + 0.5]])
    stroke = Stroke(point, 3.0, "fg")
    with_stroke = herd.herd_cut(image, grown, members=accepted, strokes=[stroke])
    covered = with_stroke.full_mask() & results[0].full_mask()
    assert covered.any()  # the user's stroke wins over the exclusion
    off = herd.herd_cut(image, grown, members=accepted, options=herd.HerdOptions(False))
    assert (off.full_mask() & taken).any()  # the toggle really switches it


def test_without_members_it_is_grabcut():
    image, animals = herd_photo(np.random.default_rng(1), count=2)
    rect = animals[0][0]
    assert np.array_equal(herd.herd_cut(image, rect).mask, grabcut(image, rect).mask)


def test_edit_again_starts_from_the_snapshot_mask():
    image, animals = herd_photo(np.random.default_rng(2), count=2, bush=(70, 110, 50))
    rect, truth = animals[0]
    fresh = herd.herd_cut(image, rect)
    edited = truth.copy()
    edited[:, : rect[0] + rect[2] // 2] = False  # the user kept only the front half
    again = herd.herd_cut(image, rect, initial=edited)
    assert iou(again.full_mask(), edited) > iou(fresh.full_mask(), edited)


def test_flags_name_pieces_border_and_small():
    mask = np.zeros((20, 40), bool)
    mask[2:8, 0:10] = mask[12:18, 25:38] = True  # the left piece reaches x = 0
    assert cut_flags(mask, (0, 5, 40, 20), (100, 100)) == ("pieces", "border")
    tiny = np.zeros((20, 20), bool)
    tiny[5:8, 5:8] = True
    assert cut_flags(tiny, (10, 10, 20, 20), (100, 100), herd_fill=1.0) == ("small",)


def test_masks_are_told_from_photos():
    image, animals = herd_photo(np.random.default_rng(0), count=2)
    assert not looks_like_mask(image)
    gray = animals[0][1].astype(np.uint8) * 255
    assert looks_like_mask(np.dstack([gray] * 3))
    rgba = np.zeros((*gray.shape, 4), np.uint8)
    rgba[..., 3] = gray
    assert looks_like_mask(rgba)
    assert not looks_like_mask(np.full((20, 20, 3), 120, np.uint8))


def test_proposals_find_the_other_animals_of_a_herd():
    from herdstudio.core.cut.proposals import box_iou, propose_boxes

    image, animals = herd_photo(np.random.default_rng(4), bush=(70, 110, 50))
    rect, truth = animals[0]
    x, y, w, h = rect
    member = herd.Member(truth[y : y + h, x : x + w], rect)
    found = propose_boxes(image, [member])
    hits = [any(box_iou(p.bbox, r) >= 0.5 for p in found) for r, _ in animals[1:]]
    assert sum(hits) >= 3
    assert not any(box_iou(p.bbox, rect) >= 0.5 for p in found)


@pytest.mark.filterwarnings("ignore:__array__ implementation:DeprecationWarning")
def test_a_cut_that_spans_little_of_its_box_is_retried_from_the_centre(shared_data):
    """COCO photo 312's leftmost elephant: the rectangle-only cut first takes a patch of its
    belly (IoU 0.14); the cut seeded at the box's centre finds the elephant."""
    coco_folder = shared_data / "coco-herds"
    pytest.importorskip("pycocotools")
    import contextlib
    import io

    from pycocotools.coco import COCO

    from herdstudio.core.project.disk.imageio import load_image

    with contextlib.redirect_stdout(io.StringIO()):
        coco = COCO(str(coco_folder / "coco-instances" / "instances_train2017.json"))
    image = load_image(coco_folder / "images" / "train2017" / "000000000312.jpg")
    anns = [a for a in coco.loadAnns(coco.getAnnIds(imgIds=312)) if a["category_id"] == 22]
    first = min(anns, key=lambda a: a["bbox"][0])
    x, y, w, h = first["bbox"]
    height, width = image.shape[:2]
    x0, y0 = max(0, int(x) - 4), max(0, int(y) - 4)
    rect = (x0, y0, min(width, int(x + w) + 5) - x0, min(height, int(y + h) + 5) - y0)
    truth = coco.annToMask(first).astype(bool)
    assert iou(grabcut(image, rect).full_mask(), truth) > 0.7

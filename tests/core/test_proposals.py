"""Proposals for the rest of the herd: animals of the accepted one's shape at other sizes
and facing the other way are found, animal-coloured things of another shape are not, the
boxes snap to the animals, and the photo's size does not change the answer."""

from __future__ import annotations

import contextlib
import io

import cv2
import numpy as np
import pytest
from factories.herd_synth import FUR, GRASS, animal

from herdstudio.core.cut.cleanup import mask_to_bbox
from herdstudio.core.cut.proposal_check import (
    edge_descriptors,
    edge_similarity,
    hog_window,
    refine_box,
)
from herdstudio.core.cut.proposals import box_iou, propose_boxes
from herdstudio.core.cut.shape_prior import Member

# (x, y, scale, mirrored) of each animal; the first is the accepted one.
HERD = ((70, 70, 1.0, False), (190, 80, 0.6, False), (300, 75, 1.4, True), (450, 70, 0.8, True))


def scene(rng: np.random.Generator, upscale: int = 1):
    """A textured meadow with four animals (one shape, several sizes, both facings), a
    fur-coloured log and a fur-coloured boulder; the animals' bool masks."""
    height, width = 170, 560
    labels = np.zeros((height, width), np.uint8)
    for value, (x, y, scale, mirrored) in enumerate(HERD, start=1):
        one = np.zeros_like(labels)
        animal(one, width - x if mirrored else x, y, scale, value)
        one = one[:, ::-1] if mirrored else one
        labels = np.where(one > 0, one, labels)
    clutter = np.zeros_like(labels)
    cv2.rectangle(clutter, (330, 140), (520, 158), 1, -1)  # a log
    cv2.circle(clutter, (520, 40), 22, 1, -1)  # a boulder
    blobs = cv2.GaussianBlur(rng.normal(0, 1, (height, width)), (0, 0), 5)
    image = np.array(GRASS) + 12 * blobs[..., None] / blobs.std()
    fur = np.array(FUR) + 12 * rng.normal(0, 1, (height, width, 1))
    image = np.where(((labels > 0) | (clutter > 0))[..., None], fur, image)
    image = np.clip(image + 6 * rng.normal(0, 1, image.shape), 0, 255).astype(np.uint8)
    masks = [labels == v for v in range(1, len(HERD) + 1)]
    if upscale > 1:
        size = (width * upscale, height * upscale)
        image = cv2.resize(image, size, interpolation=cv2.INTER_LINEAR)
        masks = [
            cv2.resize(m.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST) > 0 for m in masks
        ]
    return image, masks


def member(mask: np.ndarray) -> Member:
    x, y, w, h = mask_to_bbox(mask)
    return Member(mask[y : y + h, x : x + w], (x, y, w, h))


def test_other_sizes_and_facings_are_found_and_clutter_is_not():
    image, masks = scene(np.random.default_rng(0))
    found = propose_boxes(image, [member(masks[0])])
    boxes = [mask_to_bbox(m) for m in masks]
    for box in boxes[1:]:
        assert any(box_iou(p.bbox, box) >= 0.5 for p in found), (box, found)
    assert not any(box_iou(p.bbox, boxes[0]) >= 0.3 for p in found)  # the accepted one
    for clutter in ((330, 140, 191, 19), (498, 18, 45, 45)):
        assert not any(box_iou(p.bbox, clutter) >= 0.3 for p in found), (clutter, found)
    assert all(any(box_iou(p.bbox, b) >= 0.5 for b in boxes) for p in found)


def test_two_accepted_animals_leave_the_other_two():
    image, masks = scene(np.random.default_rng(1))
    found = propose_boxes(image, [member(masks[0]), member(masks[2])])
    boxes = [mask_to_bbox(m) for m in masks]
    for box in (boxes[1], boxes[3]):
        assert any(box_iou(p.bbox, box) >= 0.5 for p in found)
    for box in (boxes[0], boxes[2]):
        assert not any(box_iou(p.bbox, box) >= 0.3 for p in found)


def test_a_box_off_the_animal_snaps_to_it():
    image, masks = scene(np.random.default_rng(2))
    x, y, w, h = truth = mask_to_bbox(masks[2])
    silhouette = masks[2][y : y + h, x : x + w][:, ::-1].astype(np.float32)
    off = (x + 0.2 * w, y - 0.1 * h, 0.85 * w, 0.9 * h)
    snapped = refine_box(image, off, silhouette)
    assert snapped is not None
    assert box_iou(snapped, truth) > max(0.8, box_iou(off, truth))


def test_edges_tell_the_herd_from_clutter_either_way_round():
    image, masks = scene(np.random.default_rng(5))
    gray = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    example = mask_to_bbox(masks[0])
    window = hog_window(example)
    reference = edge_descriptors(gray, example, window)
    herd = [edge_similarity(gray, mask_to_bbox(m), window, reference) for m in masks[1:]]
    clutter = [
        edge_similarity(gray, box, window, reference)
        for box in ((330, 140, 191, 19), (498, 18, 45, 45), (100, 100, 60, 60))
    ]
    assert min(herd) > max(clutter) + 0.05  # the mirrored ones (2 and 3) included


def test_the_photo_size_does_not_change_the_proposals():
    small_image, small_masks = scene(np.random.default_rng(3))
    big_image, big_masks = scene(np.random.default_rng(3), upscale=3)
    small = propose_boxes(small_image, [member(small_masks[0])])
    big = propose_boxes(big_image, [member(big_masks[0])])
    assert len(small) == len(big) > 0
    for a, b in zip(small, big, strict=True):
        assert box_iou([3 * v for v in a.bbox], b.bbox) > 0.8


def test_dismissed_boxes_are_not_proposed_again():
    image, masks = scene(np.random.default_rng(4))
    first = propose_boxes(image, [member(masks[0])])
    again = propose_boxes(image, [member(masks[0])], dismissed=[first[0].bbox])
    assert not any(box_iou(p.bbox, first[0].bbox) >= 0.5 for p in again)
    assert len(again) == len(first) - 1


@pytest.mark.filterwarnings("ignore:__array__ implementation:DeprecationWarning")
def test_elephants_in_a_line_are_found_on_coco_597(shared_data):
    """COCO photo 597 (a train photo of the benchmark): after the leftmost elephant, the
    six others are proposed, with few boxes on the trees."""
    pytest.importorskip("pycocotools")
    from pycocotools.coco import COCO

    from herdstudio.core.project.disk.imageio import load_image

    folder = shared_data / "coco-herds"
    with contextlib.redirect_stdout(io.StringIO()):
        coco = COCO(str(folder / "coco-instances" / "instances_train2017.json"))
    image = load_image(folder / "images" / "train2017" / "000000000597.jpg")
    anns = sorted(coco.loadAnns(coco.getAnnIds(imgIds=597)), key=lambda a: a["bbox"][0])
    masks = [coco.annToMask(a).astype(bool) for a in anns if a["category_id"] == 22]
    boxes = [mask_to_bbox(m) for m in masks[1:]]
    found = propose_boxes(image, [member(masks[0])])
    hits = {i for p in found for i, b in enumerate(boxes) if box_iou(p.bbox, b) >= 0.5}
    good = sum(any(box_iou(p.bbox, b) >= 0.5 for b in boxes) for p in found)
    assert len(hits) >= 5
    assert good / len(found) >= 0.5


def test_a_flat_photo_gets_no_proposals():
    mask = np.zeros((40, 50), bool)
    mask[5:35, 5:45] = True
    flat = np.full((120, 160, 3), 90, np.uint8)
    assert propose_boxes(flat, [Member(mask, (10, 10, 50, 40))]) == []
    assert propose_boxes(flat, []) == []


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_an_animal_of_another_color_but_the_same_shape_is_found(seed):
    """A pale animal in a dark herd (a white sheep beside the black one that was cut): the
    colour evidence does not see it, the accepted animal's outline does."""
    rng = np.random.default_rng(seed)
    image, masks = scene(rng)
    pale = np.clip(np.array((215, 210, 200)) + 12 * rng.normal(0, 1, (*masks[2].shape, 3)), 0, 255)
    image[masks[2]] = pale[masks[2]].astype(np.uint8)
    found = propose_boxes(image, [member(masks[0])])
    assert any(box_iou(p.bbox, mask_to_bbox(masks[2])) >= 0.5 for p in found), found
    boxes = [mask_to_bbox(m) for m in masks]
    assert all(any(box_iou(p.bbox, b) >= 0.5 for b in boxes) for p in found)

"""The COCO herd photos and the simulated user of the herd-cut benchmarks.

``load_photo`` reads a photo of ``../shared/data/coco-herds`` and its animals (each
rectangle the COCO box grown by ``GROW`` px; masks from the instances JSON for the train
photos, the panoptic PNGs for the val ones, boxes only for 11760); ``plain`` is OpenCV's
GrabCut alone; ``drag_stroke`` and ``disc_stroke`` are the simulated corrections (see
bench_herd_cut.py). Shared by bench_herd_cut.py, bench_herd_cut_tools.py,
bench_herd_cut_errors.py and bench_herd_cut_speed.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from herdstudio.core.cut.segmentation import Stroke
from herdstudio.core.project.disk.imageio import load_image

DATA = Path(__file__).resolve().parent.parent.parent / "shared" / "data"
COCO = DATA / "coco-herds"
GROW = 4
TARGET_IOU = 0.90
MAX_STROKES = 10
TRAIN = (143, 144, 154, 312, 520, 597)
VAL = (5992, 7108)
ANIMALS = {16, 19, 20, 21, 22, 23, 24, 25}


def _grow(box, shape):
    x, y, w, h = box
    height, width = shape
    x0, y0 = max(0, int(np.floor(x - GROW))), max(0, int(np.floor(y - GROW)))
    x1, y1 = min(width, int(np.ceil(x + w + GROW))), min(height, int(np.ceil(y + h + GROW)))
    return x0, y0, x1 - x0, y1 - y0


def load_photo(image_id: int) -> tuple[np.ndarray, list[tuple[tuple, np.ndarray | None]]]:
    """The photo and its animals as (grown rect, bool full mask or None), left to right."""

    split = "train2017" if image_id in TRAIN else "val2017"
    image = load_image(COCO / "images" / split / f"{image_id:012d}.jpg")
    shape = image.shape[:2]
    animals = []
    if split == "train2017":
        coco = _coco()
        for ann in coco.loadAnns(coco.getAnnIds(imgIds=image_id, iscrowd=False)):
            if ann["category_id"] in ANIMALS:
                animals.append((_grow(ann["bbox"], shape), coco.annToMask(ann).astype(bool)))
    else:
        panoptic = json.loads((COCO / "panoptic" / "panoptic_val2017.json").read_text())
        entry = [a for a in panoptic["annotations"] if a["image_id"] == image_id]
        if entry:
            png = COCO / "panoptic" / "panoptic_val2017" / entry[0]["file_name"]
            rgb = cv2.cvtColor(cv2.imread(str(png)), cv2.COLOR_BGR2RGB).astype(np.int64)
            ids = rgb[..., 0] + 256 * rgb[..., 1] + 65536 * rgb[..., 2]
            for seg in entry[0]["segments_info"]:
                if seg["category_id"] in ANIMALS:
                    animals.append((_grow(seg["bbox"], shape), ids == seg["id"]))
        else:  # boxes only (11760): YOLO det, class 22 = zebra
            height, width = shape
            text = (COCO / "yolo-det" / split / f"{image_id:012d}.txt").read_text()
            for line in text.splitlines():
                c, cx, cy, w, h = (float(v) for v in line.split())
                if int(c) in (14, 17, 18, 19, 20, 22, 23):
                    box = ((cx - w / 2) * width, (cy - h / 2) * height, w * width, h * height)
                    animals.append((_grow(box, shape), None))
    animals.sort(key=lambda a: a[0][0])
    return image, animals


_COCO_CACHE: list = []


def _coco():
    from pycocotools.coco import COCO as Coco

    if not _COCO_CACHE:
        import contextlib
        import io

        with contextlib.redirect_stdout(io.StringIO()):
            _COCO_CACHE.append(Coco(str(COCO / "coco-instances" / "instances_train2017.json")))
    return _COCO_CACHE[0]


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


def plain(image: np.ndarray, rect) -> np.ndarray:
    labels = np.zeros(image.shape[:2], np.uint8)
    cv2.setRNGSeed(0)
    cv2.grabCut(
        np.ascontiguousarray(image[:, :, :3]),
        labels,
        tuple(rect),
        np.zeros((1, 65)),
        np.zeros((1, 65)),
        5,
        cv2.GC_INIT_WITH_RECT,
    )
    return (labels & 1).astype(bool)


def _largest_wrong(pred: np.ndarray, truth: np.ndarray):
    """The largest wrongly labelled region (bool, photo-sized) and its depth map.

    Missing and extra pixels are separate regions (a user paints one or the other; where
    the two touch, one region of both would get a stroke half of the wrong kind)."""
    best = None
    for wrong in (pred & ~truth, truth & ~pred):
        count, labels, stats, _ = cv2.connectedComponentsWithStats(
            wrong.astype(np.uint8), connectivity=8
        )
        if count > 1:
            largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
            if best is None or stats[largest, cv2.CC_STAT_AREA] > best[0]:
                best = (stats[largest, cv2.CC_STAT_AREA], labels == largest)
    region = best[1]
    depth = cv2.distanceTransform(np.pad(region, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
    return region, depth


def disc_stroke(pred: np.ndarray, truth: np.ndarray) -> Stroke:
    """The first pass's stroke (bench_grabcut.py's): a sure disc at the innermost point of
    the largest wrong region, radius its depth clipped to 1-10 px."""
    _, depth = _largest_wrong(pred, truth)
    row, col = np.unravel_index(int(np.argmax(depth)), depth.shape)
    radius = float(np.clip(depth[row, col], 1, 10))
    return Stroke(np.array([[col + 0.5, row + 0.5]]), radius, "fg" if truth[row, col] else "bg")


def drag_stroke(pred: np.ndarray, truth: np.ndarray) -> Stroke:
    """What a user does about the largest wrong region: one drag of a brush about as wide
    as the region, along its middle, so it stays inside the region.

    The brush radius is the median depth (distance transform) of the region's medial
    ridge (its local depth maxima of at least half the deepest point's), at least 1 px;
    the path is the ridge points at least that deep, ordered along the region's main
    axis (a long thin band along an outline is fixed by one drag along it, as with a real
    brush; a round blob gets a short drag through its centre)."""
    region, depth = _largest_wrong(pred, truth)
    deepest = float(depth.max())
    ridge = region & (depth >= cv2.dilate(depth, np.ones((3, 3), np.uint8)) - 1e-3)
    ridge &= depth >= 0.5 * deepest
    radius = max(1.0, float(np.median(depth[ridge])))
    rows, cols = np.nonzero(ridge & (depth >= min(radius, deepest)))
    points = np.stack([cols, rows], axis=1).astype(np.float64) + 0.5
    if len(points) > 1:
        centred = points - points.mean(axis=0)
        axis = np.linalg.svd(centred, full_matrices=False)[2][0]
        points = points[np.argsort(centred @ axis)]
        step = max(1, round(radius / 2))
        points = np.concatenate([points[::step], points[-1:]])
    row, col = int(rows[0]), int(cols[0])
    return Stroke(points, radius, "fg" if truth[row, col] else "bg")


STROKE_MODELS = {"drag": drag_stroke, "disc": disc_stroke}

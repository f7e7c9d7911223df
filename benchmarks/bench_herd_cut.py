"""Herd-aware cutting on real herd photos, against plain GrabCut and the per-animal cut.

Usage (from the repository root; the real data lives in ../shared/data)::

    nice python benchmarks/bench_herd_cut.py [--section cut strokes ...] [--photos ID ...]

Data: the COCO herd photos of ``../shared/data/coco-herds`` (instances JSON for the train
photos, panoptic PNGs for the val photos; 11760 has boxes only and is used by the
proposal section alone). Each animal's rectangle is its COCO box grown by 4 px.

- ``cut``: every animal of a photo cut left to right (by box x), rectangle only, each
  accepted as the tool cut it (a user who does not correct). Methods: ``plain``
  (``cv2.grabCut`` on the whole photo, 5 iterations, ``GC_INIT_WITH_RECT``),
  ``per-animal`` (``segmentation.grabcut``, no herd) and ``herd`` (``herd.herd_cut`` with
  the animals accepted so far). IoU per animal against its COCO mask.
- ``strokes``: the same, but before each accept simulated sure strokes until IoU 0.90
  (cap 10), each a refine; strokes per animal, and the corrected masks are what later
  animals see. Stroke models (``--stroke-models``): ``drag`` (a user's drag along the
  middle of the largest wrong region with a brush about as wide as it, ``drag_stroke``)
  and ``disc`` (the first pass's: one click-sized disc at the region's innermost point,
  radius its depth clipped to 1-10 px, as bench_grabcut.py).
- ``proposals``: after the leftmost animal is accepted (as cut, herd-aware), the
  proposals' recall and precision against the COCO boxes (IoU >= 0.5), over all photos.
- ``grabcut``: the single-animal sets (GrabCut-13, Weizmann 1-60) with ``herd_cut`` and no
  members, which must equal ``grabcut`` (no regression).
- ``accept``: the GUI-thread time of each Accept in the real cut panel (offscreen) on a
  24 MP photo filling up with 30 snapshots.

Tuned/held out: the constants of core/cut/herd.py, shape_prior.py and
``segmentation.PLAUSIBLE_SPAN`` were tuned on the train photos (143, 144, 154, 312, 520,
597); the val photos (5992, 7108) were only scored (see RESULTS.md for the one exception).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path

import cv2
import numpy as np

from herdstudio.core.cut import herd, together
from herdstudio.core.cut.segmentation import Stroke, grabcut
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


def cut_one(method: str, image, rect, members, strokes=(), previous=None):
    if method == "per-animal":
        return grabcut(image, rect, strokes=strokes, previous=previous)
    return herd.herd_cut(image, rect, members=members, strokes=strokes, previous=previous)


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


def _photo_mask(piece, shape) -> np.ndarray:
    out = np.zeros(shape, bool)
    if piece is not None:
        x, y, w, h = piece.bbox
        out[y : y + h, x : x + w] = piece.mask
    return out


def run_joint(image, animals) -> tuple[list[float], int]:
    """IoUs of ``together.cut_all`` over every box at once, and the boxes left empty."""
    result = together.cut_all(image, [rect for rect, _ in animals])
    shape = image.shape[:2]
    ious = [
        iou(_photo_mask(p, shape), t) for p, (_, t) in zip(result.animals, animals, strict=True)
    ]
    return ious, sum(p is None for p in result.animals)


def run_retake(image, animals) -> tuple[list[float], int]:
    """Left to right with ``together.cut_one`` (every earlier cut unlocked), take-backs
    applied: the IoUs of the final cuts and the rectangles refused."""
    members: list[herd.Member] = []
    owner: list[int] = []
    refused = 0
    for k, (rect, _) in enumerate(animals):
        first, joint = together.cut_one(image, rect, members=members, free=range(len(members)))
        piece = None if first.is_empty else herd.Member(first.mask, first.bbox)
        if joint is not None:
            piece = joint.animals[0]
            for index, smaller in joint.retaken.items():
                members[index] = smaller
        if piece is None:
            refused += 1
            continue
        members.append(piece)
        owner.append(k)
    ious = [0.0] * len(animals)
    for piece, k in zip(members, owner, strict=True):
        ious[k] = iou(_photo_mask(piece, image.shape[:2]), animals[k][1])
    return ious, refused


def run_photo(method: str, image, animals, correct: bool, model: str = "drag"):
    """IoUs (and strokes used) of every animal, cut left to right, each accepted."""
    if method in ("joint", "retake"):
        ious, refused = (run_joint if method == "joint" else run_retake)(image, animals)
        return ious, [refused]
    members: list[herd.Member] = []
    ious, strokes_used = [], []
    for rect, truth in animals:
        if method == "plain":
            pred = plain(image, rect)
            ious.append(iou(pred, truth))
            continue
        result = cut_one(method, image, rect, members)
        pred = result.full_mask()
        strokes: list[Stroke] = []
        while correct and iou(pred, truth) < TARGET_IOU and len(strokes) < MAX_STROKES:
            strokes.append(STROKE_MODELS[model](pred, truth))
            result = cut_one(method, image, rect, members, strokes, result)
            pred = result.full_mask()
        ious.append(iou(pred, truth))
        strokes_used.append(len(strokes) if iou(pred, truth) >= TARGET_IOU else MAX_STROKES)
        if not result.is_empty:
            members.append(herd.Member(result.mask, result.bbox))
        elif not correct:
            strokes_used.append(-1)  # counted as refused below
    return ious, strokes_used


def section_cut(photos, correct: bool, models: tuple[str, ...] = ("drag",)) -> None:
    if correct:  # a column per (method, stroke model)
        methods = tuple(f"{m} {s}" for s in models for m in ("per-animal", "herd"))
    else:
        methods = ("plain", "per-animal", "herd", "retake", "joint")
    title = "simulated strokes to IoU 0.90" if correct else "rectangle only, left to right"
    print(f"## COCO herds, {title}\n")
    head = "| photo | set | animals | " + " | ".join(methods) + " |"
    print(head)
    print("|" + "---|" * (3 + len(methods)))
    totals = {m: {"train": [], "val": []} for m in methods}
    strokes_tot = {m: [] for m in methods}
    refused_tot = dict.fromkeys(methods, 0)
    for image_id in photos:
        image, animals = load_photo(image_id)
        animals = [a for a in animals if a[1] is not None]
        if not animals:
            continue
        part = "train" if image_id in TRAIN else "val"
        cells = []
        for method in methods:
            start = time.perf_counter()
            name, _, model = method.partition(" ")
            ious, used = run_photo(name, image, animals, correct, model or "drag")
            totals[method][part] += ious
            strokes_tot[method] += used
            if correct:
                cells.append(f"{np.mean(used):.2f} strokes (IoU {np.mean(ious):.3f})")
            else:
                refused = _refused(name, used)
                refused_tot[method] += refused
                note = f", {refused} refused" if refused else ""
                cells.append(f"{np.mean(ious):.3f} ({time.perf_counter() - start:.1f} s{note})")
        print(f"| {image_id} | {part} | {len(animals)} | " + " | ".join(cells) + " |", flush=True)
    for label, parts in (
        ("train (tuned)", ("train",)),
        ("val (held out)", ("val",)),
        ("all", ("train", "val")),
    ):
        cells = []
        for method in methods:
            values = sum((totals[method][p] for p in parts), [])
            cells.append(f"{np.mean(values):.3f}" if values else "-")
        n = len(sum((totals[methods[0]][p] for p in parts), []))
        print(f"| **{label}** | | {n} | " + " | ".join(cells) + " |")
    if correct:
        cells = [f"{np.mean(strokes_tot[m]):.2f}" for m in methods]
        print("| **strokes / animal, all** | | | " + " | ".join(cells) + " |")
    else:
        cells = [str(refused_tot[m]) for m in methods]
        print("| **rectangles refused** | | | " + " | ".join(cells) + " |")
    print()


def _refused(method: str, used: list[int]) -> int:
    """Rectangles that got no cut: counted by run_photo (plain GrabCut never refuses)."""
    if method in ("joint", "retake"):
        return used[0]
    return sum(1 for u in used if u == -1)


def section_proposals(photos) -> None:
    """Recall and precision of the proposals after the leftmost animal is accepted, per
    photo and over the train (tuned) and val (held out) photos and all of them."""
    from herdstudio.core.cut.cleanup import crop_to_mask, mask_to_bbox
    from herdstudio.core.cut.proposals import box_iou, propose_boxes

    print("## Proposals after one accepted animal (IoU >= 0.5 with a COCO box)\n")
    print("| photo | others | first cut as | proposed | found | false | recall | precision | s |")
    print("|---|---|---|---|---|---|---|---|---|")
    totals: dict[tuple[str, str], list[int]] = {}
    missed: list[str] = []
    for image_id in photos:
        image, animals = load_photo(image_id)
        (rect, truth), others = animals[0], animals[1:]
        boxes = [
            mask_to_bbox(t)
            if t is not None
            else (r[0] + GROW, r[1] + GROW, r[2] - 2 * GROW, r[3] - 2 * GROW)
            for r, t in others
        ]
        firsts = [("as cut", herd.herd_cut(image, rect))]
        if truth is not None:
            mask, bbox = crop_to_mask(truth)
            firsts.append(("COCO mask", herd.Member(mask, bbox)))
        split = "train" if image_id in TRAIN else "val"
        for label, first in firsts:
            start = time.perf_counter()
            found = propose_boxes(image, [herd.Member(first.mask, first.bbox)])
            seconds = time.perf_counter() - start
            matched = {i for p in found for i, b in enumerate(boxes) if box_iou(p.bbox, b) >= 0.5}
            false = sum(all(box_iou(p.bbox, b) < 0.5 for b in boxes) for p in found)
            size = math.sqrt(first.bbox[2] * first.bbox[3])
            missed += [
                f"{image_id} ({label}): box {b}, {math.sqrt(b[2] * b[3]) / size:.2f}x the first's "
                f"size, aspect {b[2] / b[3]:.2f} (first {first.bbox[2] / first.bbox[3]:.2f}), "
                f"best proposal IoU {max([box_iou(p.bbox, b) for p in found] or [0.0]):.2f}"
                for i, b in enumerate(boxes)
                if i not in matched
            ]
            for key in ((split, label), ("all", label)):
                total = totals.setdefault(key, [0, 0, 0])
                total[0] += len(boxes)
                total[1] += len(matched)
                total[2] += false
            print(
                f"| {image_id} ({split}) | {len(boxes)} | {label} | {len(found)} | "
                f"{len(matched)} | {false} | {len(matched) / len(boxes):.2f} | "
                f"{(len(found) - false) / max(1, len(found)):.2f} | {seconds:.2f} |",
                flush=True,
            )
    for split in ("train", "val", "all"):
        for label in ("as cut", "COCO mask"):
            if (split, label) in totals:
                count, hit, false = totals[split, label]
                print(
                    f"| **{split}** | {count} | {label} | | {hit} | {false} | "
                    f"{hit / count:.2f} | {hit / max(1, hit + false):.2f} | |"
                )
    print("\nprecision over a split: matched / (matched + false)\n")
    print("Animals not proposed:\n")
    print("\n".join(f"- {line}" for line in missed) + "\n")


def section_grabcut() -> None:
    """GrabCut-13 and Weizmann 1-60 with herd_cut and no members (must equal grabcut)."""
    sys.path.insert(0, str(Path(__file__).parent))
    import bench_grabcut as single

    print("## Single-animal sets through herd_cut (no members: the first animal of a photo)\n")
    print("| data | per-animal (grabcut) | herd_cut, no members |")
    print("|---|---|---|")
    for name, samples in (
        ("GrabCut-13", single.grabcut_samples()),
        ("Weizmann 1-60", single.horse_samples(1, 60)),
    ):
        alone = [single.score(grabcut(s[1], s[4]).full_mask(), s)[0] for s in samples]
        herded = [single.score(herd.herd_cut(s[1], s[4]).full_mask(), s)[0] for s in samples]
        print(f"| {name} | {np.mean(alone):.3f} | {np.mean(herded):.3f} |", flush=True)
    print()


def section_accept(count: int = 30, side: int = 6000) -> None:
    """GUI-thread time of each Accept in the real cut panel (offscreen), on a 24 MP photo
    whose view fills with ``count`` snapshots: the draft is set directly (GrabCut runs in
    a worker anyway), then Accept is timed up to the panel's redraw."""
    import os
    import tempfile

    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from PIL import Image
    from PySide6.QtWidgets import QApplication

    from herdstudio.core.project.model import Project, View
    from herdstudio.gui.cut.draft import Draft
    from herdstudio.gui.cut.panel import CutPanel
    from herdstudio.gui.session import Session
    from herdstudio.gui.workers import JobRunner

    app = QApplication.instance() or QApplication([])
    height = side * 2 // 3
    rng = np.random.default_rng(0)
    photo = rng.integers(0, 255, (height // 8, side // 8, 3), np.uint8)
    photo = cv2.resize(photo, (side, height), interpolation=cv2.INTER_NEAREST)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "big.png"
        Image.fromarray(photo).save(path)
        session = Session(Project(views={"side": View(id="side", image=str(path))}))
        runner = JobRunner()
        panel = CutPanel(session, runner)
        panel.resize(1280, 800)
        panel.show()
        while panel.image is None:
            app.processEvents()
            time.sleep(0.01)
        times = []
        cols, w, h = 6, side // 6, height // 5
        for i in range(count):
            x, y = (i % cols) * w, (i // cols) * h
            mask = np.zeros((h - 20, w - 20), bool)
            cv2.ellipse(
                mask.view(np.uint8), (w // 2 - 10, h // 2 - 10), (w // 3, h // 3), 0, 0, 360, 1, -1
            )
            panel.controller.drafts.draft = Draft(
                view="side", mask=mask, bbox=(x + 10, y + 10, w - 20, h - 20)
            )
            app.processEvents()
            start = time.perf_counter()
            panel.accept()
            app.processEvents()
            times.append(time.perf_counter() - start)
        runner.wait(5000)
        panel.close()
    print(f"## Accept in the cut panel, {side}x{height} photo ({side * height / 1e6:.0f} MP)\n")
    print("| snapshots | Accept (GUI thread), median ms | worst ms |")
    print("|---|---|---|")
    for lo, hi in ((0, 10), (10, 20), (20, count))[: math.ceil(count / 10)]:
        part = times[lo:hi]
        print(f"| {lo + 1}-{hi} | {1000 * np.median(part):.0f} | {1000 * max(part):.0f} |")
    print()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--section", nargs="+", default=["cut", "strokes", "proposals", "grabcut"])
    parser.add_argument("--photos", nargs="+", type=int, default=[*TRAIN, *VAL])
    parser.add_argument(
        "--stroke-models", nargs="+", choices=sorted(STROKE_MODELS), default=["drag", "disc"]
    )
    args = parser.parse_args()
    if not COCO.is_dir():
        print(f"data not found: {COCO}", file=sys.stderr)
        return 2
    print(f"machine: {platform.machine()}, {platform.python_version()}, 2 cores shared\n")
    if "cut" in args.section:
        section_cut(args.photos, correct=False)
    if "strokes" in args.section:
        section_cut(args.photos, correct=True, models=tuple(args.stroke_models))
    if "proposals" in args.section:
        section_proposals([*args.photos, 11760] if 11760 not in args.photos else args.photos)
    if "grabcut" in args.section:
        section_grabcut()
    if "accept" in args.section:
        section_accept()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

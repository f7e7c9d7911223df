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

The data and the simulated strokes are in bench_herd_cut_data.py; the speed on 24 MP
photos and the GUI-thread time of Accept are measured by bench_herd_cut_speed.py.

Tuned/held out: the constants of core/cut/herd.py, shape_prior.py and
``segmentation.PLAUSIBLE_SPAN`` were tuned on the train photos (143, 144, 154, 312, 520,
597); the val photos (5992, 7108) were only scored (see RESULTS.md for the one exception).
"""

from __future__ import annotations

import argparse
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np
from bench_herd_cut_data import (  # noqa: E402
    COCO,
    GROW,
    MAX_STROKES,
    STROKE_MODELS,
    TARGET_IOU,
    TRAIN,
    VAL,
    iou,
    load_photo,
    plain,
)

from herdstudio.core.cut import herd, together
from herdstudio.core.cut.segmentation import Stroke, grabcut


def cut_one(method: str, image, rect, members, strokes=(), previous=None):
    if method == "per-animal":
        return grabcut(image, rect, strokes=strokes, previous=previous)
    return herd.herd_cut(image, rect, members=members, strokes=strokes, previous=previous)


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


METHODS = ("plain", "per-animal", "herd", "retake", "joint")


def section_cut(
    photos, correct: bool, models: tuple[str, ...] = ("drag",), only: tuple[str, ...] = METHODS
) -> None:
    if correct:  # a column per (method, stroke model)
        methods = tuple(f"{m} {s}" for s in models for m in ("per-animal", "herd"))
    else:
        methods = tuple(m for m in METHODS if m in only)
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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--section", nargs="+", default=["cut", "strokes", "proposals", "grabcut"])
    parser.add_argument("--photos", nargs="+", type=int, default=[*TRAIN, *VAL])
    parser.add_argument(
        "--stroke-models", nargs="+", choices=sorted(STROKE_MODELS), default=["drag", "disc"]
    )
    parser.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    args = parser.parse_args()
    if not COCO.is_dir():
        print(f"data not found: {COCO}", file=sys.stderr)
        return 2
    print(f"machine: {platform.machine()}, {platform.python_version()}, 2 cores shared\n")
    if "cut" in args.section:
        section_cut(args.photos, correct=False, only=tuple(args.methods))
    if "strokes" in args.section:
        section_cut(args.photos, correct=True, models=tuple(args.stroke_models))
    if "proposals" in args.section:
        section_proposals([*args.photos, 11760] if 11760 not in args.photos else args.photos)
    if "grabcut" in args.section:
        section_grabcut()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

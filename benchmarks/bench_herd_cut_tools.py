"""The correction tools on the COCO herd photos: interactions per animal to IoU 0.90.

Usage (repository root; data in ../shared/data)::

    nice python benchmarks/bench_herd_cut_tools.py [--section strokes lasso] [--photos ID ...]

- ``strokes``: every animal cut left to right (``together.cut_one``, earlier cuts
  unlocked, as the cut panel does), then simulated corrections until IoU 0.90 (cap 10),
  per tool: ``grabcut`` (bench_herd_cut's drag stroke as a GrabCut refine, which now
  changes labels only near the stroke), ``snap`` (the same drag as a brush/eraser stroke
  snapped to the photo's regions, a hand edit) and ``mix`` (each step the better of the
  two, as a user who knows both tools; hand edits are replayed over later refines, as in
  the cut panel). ``bench_herd_cut.py --section strokes`` is the same simulation with the
  baseline's tools.
- ``lasso``: the lasso as a cut tool: N clicks evenly along each animal's true outline,
  joined along the edges (``snapping.snap_lasso``) or straight (the polygon tool); mean
  IoU per N and the clicks needed for IoU 0.90 (the smallest N tried that reaches it).

Speed (24 MP cuts, snapped strokes, the lasso) is in bench_herd_cut_speed.py. Tuned/held
out as bench_herd_cut.py (train photos tuned on; val photos only scored). The
snapping constants were set on the synthetic tests, not on these photos.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import bench_herd_cut_data as base  # noqa: E402

from herdstudio.core.cut import herd, together  # noqa: E402
from herdstudio.core.cut.snapping import snap_lasso, snap_stroke  # noqa: E402
from herdstudio.core.cut.strokes import polygon_mask  # noqa: E402

TOOLS = ("grabcut", "snap", "mix")
CLICKS = (4, 6, 8, 12, 16, 24)


def _hand(pred: np.ndarray, stroke, image: np.ndarray) -> tuple[np.ndarray, tuple]:
    """The stroke snapped to regions, applied to ``pred``; and the edit to replay."""
    mask, (x, y, w, h) = snap_stroke(image, stroke)
    out = pred.copy()
    part = out[y : y + h, x : x + w]
    part[mask] = stroke.adds
    return out, (mask, (x, y, w, h), stroke.adds)


def _replay(pred: np.ndarray, edits: list) -> np.ndarray:
    out = pred.copy()
    for mask, (x, y, w, h), adds in edits:
        out[y : y + h, x : x + w][mask] = adds
    return out


def correct(tool: str, image, rect, truth, members, result):
    """Corrections of one animal with ``tool`` until IoU 0.90: (final mask, count)."""
    pred, strokes, edits, count = result.full_mask(), [], [], 0
    while base.iou(pred, truth) < base.TARGET_IOU and count < base.MAX_STROKES:
        stroke = base.drag_stroke(pred, truth)
        count += 1
        options = []
        if tool in ("grabcut", "mix"):
            refined = herd.herd_cut(
                image, rect, members=members, strokes=[*strokes, stroke], previous=result
            )
            options.append(("grabcut", refined, _replay(refined.full_mask(), edits)))
        if tool in ("snap", "mix"):
            options.append(("snap", None, _hand(pred, stroke, image)))
        kind, refined, out = max(
            options, key=lambda o: base.iou(o[2] if o[0] == "grabcut" else o[2][0], truth)
        )
        if kind == "grabcut":
            strokes.append(stroke)
            result, pred = refined, out
        else:
            pred, edit = out
            edits.append(edit)
    return pred, count if base.iou(pred, truth) >= base.TARGET_IOU else base.MAX_STROKES


def section_strokes(photos) -> None:
    print("## COCO herds, corrections to IoU 0.90 per tool (cap 10)\n")
    print("| photo | set | animals | " + " | ".join(TOOLS) + " |")
    print("|" + "---|" * (3 + len(TOOLS)))
    totals = {t: {"train": [], "val": []} for t in TOOLS}
    finals = {t: {"train": [], "val": []} for t in TOOLS}
    for image_id in photos:
        image, animals = base.load_photo(image_id)
        animals = [a for a in animals if a[1] is not None]
        if not animals:
            continue
        part = "train" if image_id in base.TRAIN else "val"
        cells = []
        for tool in TOOLS:
            start = time.perf_counter()
            members: list[herd.Member] = []
            used, ious = [], []
            for rect, truth in animals:
                first, joint = together.cut_one(
                    image, rect, members=members, free=range(len(members))
                )
                if joint is not None and joint.animals[0] is not None:
                    for index, smaller in joint.retaken.items():
                        members[index] = smaller
                pred, count = correct(tool, image, rect, truth, members, first)
                used.append(count)
                ious.append(base.iou(pred, truth))
                if pred.any():
                    from herdstudio.core.cut.cleanup import crop_to_mask

                    members.append(herd.Member(*crop_to_mask(pred)))
            totals[tool][part] += used
            finals[tool][part] += ious
            seconds = time.perf_counter() - start
            cells.append(f"{np.mean(used):.2f} (IoU {np.mean(ious):.3f}, {seconds:.0f} s)")
        print(f"| {image_id} | {part} | {len(animals)} | " + " | ".join(cells) + " |", flush=True)
    for label, parts in (
        ("train (tuned)", ("train",)),
        ("val (held out)", ("val",)),
        ("all", ("train", "val")),
    ):
        cells = []
        for tool in TOOLS:
            values = sum((totals[tool][p] for p in parts), [])
            final = sum((finals[tool][p] for p in parts), [])
            cells.append(f"{np.mean(values):.2f} (IoU {np.mean(final):.3f})" if values else "-")
        n = len(sum((totals[TOOLS[0]][p] for p in parts), []))
        print(f"| **{label}** | | {n} | " + " | ".join(cells) + " |")
    print()


def _clicks(truth: np.ndarray, n: int) -> np.ndarray:
    """``n`` points evenly along the outer outline of the mask's largest piece."""
    contours, _ = cv2.findContours(truth.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    outline = max(contours, key=cv2.contourArea).reshape(-1, 2).astype(np.float64)
    picks = np.linspace(0, len(outline), n, endpoint=False).astype(int)
    return outline[picks] + 0.5


def section_lasso(photos) -> None:
    print("## COCO herds, the lasso as a cut tool: N clicks along each outline\n")
    print(
        "| set | animals | "
        + " | ".join(f"{n} snapped / straight" for n in CLICKS)
        + " | clicks to 0.90 (snapped) | not reached | s per lasso |"
    )
    print("|" + "---|" * (5 + len(CLICKS)))
    rows = {"train": [], "val": []}
    for image_id in photos:
        image, animals = base.load_photo(image_id)
        part = "train" if image_id in base.TRAIN else "val"
        for _, truth in animals:
            if truth is None:
                continue
            snapped, straight, seconds = [], [], []
            for n in CLICKS:
                clicks = _clicks(truth, n)
                start = time.perf_counter()
                path = snap_lasso(image, clicks)
                seconds.append(time.perf_counter() - start)
                snapped.append(base.iou(polygon_mask(path, truth.shape), truth))
                straight.append(base.iou(polygon_mask(clicks, truth.shape), truth))
            rows[part].append((snapped, straight, float(np.mean(seconds))))
    for label, parts in (("train", ("train",)), ("val", ("val",)), ("all", ("train", "val"))):
        items = sum((rows[p] for p in parts), [])
        if not items:
            continue
        cells = []
        for k in range(len(CLICKS)):
            cells.append(
                f"{np.mean([i[0][k] for i in items]):.3f} / {np.mean([i[1][k] for i in items]):.3f}"
            )
        needed = [
            next((n for n, v in zip(CLICKS, i[0], strict=True) if v >= base.TARGET_IOU), None)
            for i in items
        ]
        reached = [n for n in needed if n is not None]
        print(
            f"| {label} | {len(items)} | "
            + " | ".join(cells)
            + f" | {np.mean(reached):.1f} (of {len(reached)}) | {len(items) - len(reached)} | "
            f"{np.mean([i[2] for i in items]):.2f} |"
        )
    print()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--section", nargs="+", default=["strokes", "lasso"])
    parser.add_argument("--photos", nargs="+", type=int, default=[*base.TRAIN, *base.VAL])
    args = parser.parse_args()
    if not base.COCO.is_dir():
        print(f"data not found: {base.COCO}", file=sys.stderr)
        return 2
    print(f"machine: {platform.machine()}, {platform.python_version()}, 2 cores shared\n")
    if "lasso" in args.section:
        section_lasso(args.photos)
    if "strokes" in args.section:
        section_strokes(args.photos)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

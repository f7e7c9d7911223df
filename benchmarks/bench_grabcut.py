"""GrabCut cutting: quality on real ground truth and speed, against plain OpenCV grabCut.

Usage (from the repository root; the real data lives in ../shared/data)::

    nice python benchmarks/bench_grabcut.py [--section NAME ...] [--seeds 3] [--quick]

Sections (all by default), each printing a markdown table:

- ``quality``: rectangle alone. The 13 GrabCut-benchmark photos with their rectangles
  (``x1 y1 x2 y2``; the 128 band of the ground truth is not scored) and Weizmann horses
  1-60 (colour photo resized to its mask; rectangle = mask bbox grown by 5% per side),
  plus horses 61-160, the set the method's constants were chosen on (1-60 and the 13
  photos were only scored), and the 13 photos and horses 1-60 upscaled 4x (bicubic;
  plain not run there: tens of seconds a photo). Plain =
  ``cv2.grabCut`` on the whole photo, 5 iterations, ``GC_INIT_WITH_RECT`` (a rectangle
  covering the whole photo is shrunk by 1 px, which plain GrabCut needs). Both are run
  with OpenCV RNG seeds 0..seeds-1 (k-means starts differ); IoU and error rate are
  means over images, then over seeds; times are medians per image.
- ``strokes``: simulated user strokes from the rectangle's proposal: each stroke is a sure
  fg/bg disc (radius = the region's inner radius, 1-10 px) at the innermost point of the
  largest wrong region, applied as a refine; how many strokes reach IoU 0.90 (cap 20).
  Plain repaints the disc into its mask and reruns 5 iterations ``GC_INIT_WITH_MASK``.
- ``scribbles``: the benchmark's scribble sets 1 and 2 with the rectangle, given at once
  (fresh) or as a refine of the rectangle's proposal; plain gets them painted into its
  rectangle mask (``GC_INIT_WITH_MASK``, 5 iterations).
- ``speed``: proposal and refine time on 1-24 megapixel photos (the llama photo upscaled,
  with sensor-like noise), a llama-sized rectangle and a whole-photo rectangle.
- ``ablation``: the method with one of its parts switched off, on the same data
  (bench_grabcut_ablation.py).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import cv2
import numpy as np

from herdstudio.core.cut.segmentation import Stroke, grabcut, paint_labels
from herdstudio.core.project.disk.imageio import load_image

DATA = Path(__file__).resolve().parent.parent.parent / "shared" / "data"
GRABCUT = DATA / "grabcut-benchmark"
HORSES = DATA / "weizmann-horse"
TARGET_IOU = 0.90
MAX_STROKES = 20

Sample = tuple[str, np.ndarray, np.ndarray, np.ndarray, tuple[int, int, int, int]]
"""(name, RGB photo, ground truth bool, scored pixels bool, rect x, y, w, h)."""


# -- data ----------------------------------------------------------------------------------


def grabcut_samples() -> list[Sample]:
    out = []
    for box_file in sorted((GRABCUT / "bboxes").glob("*.txt")):
        name = box_file.stem
        image = load_image(GRABCUT / "images" / f"{name}.jpg")
        truth = cv2.imread(str(GRABCUT / "ground-truth" / f"{name}.png"), cv2.IMREAD_GRAYSCALE)
        x1, y1, x2, y2 = (int(v) for v in box_file.read_text().split())
        out.append((name, image, truth > 128, truth != 128, (x1, y1, x2 - x1, y2 - y1)))
    return out


def upscaled(samples: list[Sample], factor: int) -> list[Sample]:
    """The samples enlarged ``factor`` times (photo bicubic, ground truth nearest): a
    check that working at a capped resolution keeps edges at the photo's resolution."""
    out = []
    for name, image, truth, scored, (x, y, w, h) in samples:
        size = (image.shape[1] * factor, image.shape[0] * factor)
        big = cv2.resize(image, size, interpolation=cv2.INTER_CUBIC)
        truth, scored = (
            cv2.resize(m.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST) > 0
            for m in (truth, scored)
        )
        out.append((name, big, truth, scored, (x * factor, y * factor, w * factor, h * factor)))
    return out


def horse_samples(first: int, last: int) -> list[Sample]:
    out = []
    for number in range(first, last + 1):
        name = f"horse{number:03d}"
        truth = cv2.imread(str(HORSES / "figure_ground" / f"{name}.jpg"), cv2.IMREAD_GRAYSCALE)
        truth = truth > 127
        height, width = truth.shape
        image = cv2.resize(
            load_image(HORSES / "rgb" / f"{name}.jpg")[:, :, :3],
            (width, height),
            interpolation=cv2.INTER_AREA,
        )
        ys, xs = np.nonzero(truth)
        x0, x1, y0, y1 = xs.min(), xs.max() + 1, ys.min(), ys.max() + 1
        dx, dy = round(0.05 * (x1 - x0)), round(0.05 * (y1 - y0))
        x0, y0 = max(0, x0 - dx), max(0, y0 - dy)
        x1, y1 = min(width, x1 + dx), min(height, y1 + dy)
        rect = (int(x0), int(y0), int(x1 - x0), int(y1 - y0))
        out.append((name, image, truth, np.ones_like(truth), rect))
    return out


def scribble_strokes(name: str, folder: str) -> list[Stroke]:
    """A scribble PNG (1 = fg, 2 = bg) as strokes: one per horizontal run of pixels."""
    from PIL import Image

    marks = np.asarray(Image.open(GRABCUT / folder / f"{name}-anno.png"))
    strokes = []
    for value, label in ((2, "bg"), (1, "fg")):
        hit = np.pad(marks == value, ((0, 0), (1, 1)))
        for row in np.flatnonzero(hit.any(axis=1)):
            edges = np.flatnonzero(np.diff(hit[row].astype(np.int8)))
            for start, stop in zip(edges[::2], edges[1::2], strict=True):
                points = np.array([[start + 0.5, row + 0.5], [stop - 0.5, row + 0.5]])
                strokes.append(Stroke(points, 0.5, label))
    return strokes


# -- scoring and the two methods --------------------------------------------------------------


def score(pred: np.ndarray, sample: Sample) -> tuple[float, float]:
    """(IoU, error rate) over the scored pixels."""
    _, _, truth, scored, _ = sample
    p, t = pred[scored], truth[scored]
    return float((p & t).sum() / max(1, (p | t).sum())), float((p != t).mean())


def plain_rect(sample: Sample) -> tuple[int, int, int, int]:
    _, image, _, _, (x, y, w, h) = sample
    height, width = image.shape[:2]
    if x <= 0 and y <= 0 and x + w >= width and y + h >= height:
        return 1, 1, width - 2, height - 2
    return x, y, w, h


class Plain:
    """OpenCV's grabCut on the whole photo, as its sample does."""

    def __init__(self, sample: Sample, seed: int) -> None:
        self.image = np.ascontiguousarray(sample[1][:, :, :3])
        self.labels = np.zeros(self.image.shape[:2], np.uint8)
        self.models = (np.zeros((1, 65)), np.zeros((1, 65)))
        cv2.setRNGSeed(seed)
        cv2.grabCut(
            self.image, self.labels, plain_rect(sample), *self.models, 5, cv2.GC_INIT_WITH_RECT
        )

    def refine(self, strokes: list[Stroke]) -> None:
        self.labels = paint_labels(self.labels, strokes)
        cv2.grabCut(self.image, self.labels, None, *self.models, 5, cv2.GC_INIT_WITH_MASK)

    @property
    def mask(self) -> np.ndarray:
        return (self.labels & 1).astype(bool)


def plain_with_strokes(sample: Sample, strokes: list[Stroke], seed: int) -> np.ndarray:
    """Plain GrabCut from the rectangle's labels with the strokes painted in."""
    image = np.ascontiguousarray(sample[1][:, :, :3])
    x, y, w, h = plain_rect(sample)
    labels = np.zeros(image.shape[:2], np.uint8)
    labels[y : y + h, x : x + w] = cv2.GC_PR_FGD
    labels = paint_labels(labels, strokes)
    cv2.setRNGSeed(seed)
    cv2.grabCut(image, labels, None, np.zeros((1, 65)), np.zeros((1, 65)), 5, cv2.GC_INIT_WITH_MASK)
    return (labels & 1).astype(bool)


@contextmanager
def timed(into: dict[str, list[float]]) -> Iterator[None]:
    wall, cpu = time.perf_counter(), time.process_time()
    yield
    into.setdefault("wall", []).append(time.perf_counter() - wall)
    into.setdefault("cpu", []).append(time.process_time() - cpu)


# -- sections ----------------------------------------------------------------------------------


def quality(sets: dict[str, list[Sample]], seeds: int) -> None:
    print("## Rectangle alone\n")
    print("| data | method | mean IoU | min IoU | error rate | median s (wall / cpu) |")
    print("|---|---|---|---|---|---|")
    for set_name, samples in sets.items():
        methods = ("herdstudio",) if "upscaled" in set_name else ("plain", "herdstudio")
        for method in methods:
            ious, errors, times = [], [], {}
            lows = []
            for seed in range(seeds):
                results = []
                for sample in samples:
                    with timed(times):
                        if method == "plain":
                            pred = Plain(sample, seed).mask
                        else:
                            pred = grabcut(sample[1], sample[4], rng=seed).full_mask()
                    results.append(score(pred, sample))
                ious.append(np.mean([r[0] for r in results]))
                errors.append(np.mean([r[1] for r in results]))
                lows.append(min(r[0] for r in results))
            spread = f" ({min(ious):.3f}-{max(ious):.3f})" if seeds > 1 else ""
            print(
                f"| {set_name} | {method} | {np.mean(ious):.3f}{spread} | {min(lows):.3f} "
                f"| {100 * np.mean(errors):.2f}% | {statistics.median(times['wall']):.3f} / "
                f"{statistics.median(times['cpu']):.3f} |",
                flush=True,
            )
    print()


def worst_region_stroke(pred: np.ndarray, sample: Sample) -> Stroke:
    """A sure disc at the innermost point of the largest wrongly labelled region."""
    _, _, truth, scored, _ = sample
    wrong = ((pred != truth) & scored).astype(np.uint8)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(wrong, connectivity=8)
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    region = np.pad(labels == largest, 1).astype(np.uint8)
    depth = cv2.distanceTransform(region, cv2.DIST_L2, 5)[1:-1, 1:-1]
    row, col = np.unravel_index(int(np.argmax(depth)), depth.shape)
    radius = float(np.clip(depth[row, col], 1, 10))
    label = "fg" if truth[row, col] else "bg"
    return Stroke(np.array([[col + 0.5, row + 0.5]]), radius, label)


def strokes_needed(sample: Sample, method: str) -> tuple[int | None, float]:
    """Strokes until IoU >= TARGET_IOU (None if not within MAX_STROKES), and the final IoU."""
    strokes: list[Stroke] = []
    if method == "plain":
        plain = Plain(sample, 0)
        pred = plain.mask
    else:
        result = grabcut(sample[1], sample[4])
        pred = result.full_mask()
    for count in range(MAX_STROKES + 1):
        value = score(pred, sample)[0]
        if value >= TARGET_IOU or count == MAX_STROKES:
            return (count if value >= TARGET_IOU else None), value
        stroke = worst_region_stroke(pred, sample)
        strokes.append(stroke)
        if method == "plain":
            plain.refine([stroke])
            pred = plain.mask
        else:
            result = grabcut(sample[1], sample[4], strokes=strokes, previous=result)
            pred = result.full_mask()
    raise AssertionError("unreachable")


def simulated_strokes(sets: dict[str, list[Sample]]) -> None:
    print(f"## Simulated strokes to IoU {TARGET_IOU:.2f} (cap {MAX_STROKES})\n")
    print(
        "| data | method | reach 0.90 | at 0 strokes | mean strokes (reached) | median "
        f"| mean strokes (unreached = {MAX_STROKES}) | mean final IoU |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for set_name, samples in sets.items():
        for method in ("plain", "herdstudio"):
            runs = [strokes_needed(sample, method) for sample in samples]
            reached = [n for n, _ in runs if n is not None]
            capped = [MAX_STROKES if n is None else n for n, _ in runs]
            print(
                f"| {set_name} | {method} | {len(reached)}/{len(runs)} "
                f"| {sum(n == 0 for n in reached)} "
                f"| {np.mean(reached) if reached else float('nan'):.2f} "
                f"| {statistics.median(reached) if reached else float('nan'):.0f} "
                f"| {np.mean(capped):.2f} | {np.mean([v for _, v in runs]):.3f} |",
                flush=True,
            )
    print()


def scribbles(samples: list[Sample]) -> None:
    print("## Rectangle plus the benchmark's scribbles (13 photos)\n")
    print("| scribbles | method | mean IoU | error rate | median s (herdstudio: wall) |")
    print("|---|---|---|---|---|")
    proposals = {s[0]: grabcut(s[1], s[4]) for s in samples}
    for folder in ("scribbles-set-1", "scribbles-set-2"):
        rows: dict[str, list[tuple[float, float]]] = {}
        times: dict[str, dict[str, list[float]]] = {}
        for sample in samples:
            strokes = scribble_strokes(sample[0], folder)
            rows.setdefault("plain", []).append(
                score(plain_with_strokes(sample, strokes, 0), sample)
            )
            with timed(times.setdefault("herdstudio, at once", {})):
                fresh = grabcut(sample[1], sample[4], strokes=strokes)
            rows.setdefault("herdstudio, at once", []).append(score(fresh.full_mask(), sample))
            with timed(times.setdefault("herdstudio, refine", {})):
                refined = grabcut(
                    sample[1], sample[4], strokes=strokes, previous=proposals[sample[0]]
                )
            rows.setdefault("herdstudio, refine", []).append(score(refined.full_mask(), sample))
        for method, results in rows.items():
            took = times.get(method)
            seconds = f"{statistics.median(took['wall']):.3f}" if took else "-"
            print(
                f"| {folder} | {method} | {np.mean([r[0] for r in results]):.3f} "
                f"| {100 * np.mean([r[1] for r in results]):.2f}% | {seconds} |",
                flush=True,
            )
    print()


def speed(repeats: int) -> None:
    source = load_image(GRABCUT / "images" / "llama.jpg")
    x1, y1, x2, y2 = 112, 106, 370, 371
    print("## Speed on big photos (median of", repeats, "runs)\n")
    print("| photo | rectangle | proposal s (wall / cpu) | refine s (wall / cpu) |")
    print("|---|---|---|---|")
    rng = np.random.default_rng(0)
    for width, height in ((1200, 800), (3000, 2000), (4240, 2830), (6000, 4000)):
        photo = cv2.resize(source, (width, height), interpolation=cv2.INTER_CUBIC)
        noise = rng.normal(0, 4, photo.shape).astype(np.float32)
        photo = np.clip(photo + noise, 0, 255).astype(np.uint8)
        fx, fy = width / source.shape[1], height / source.shape[0]
        rect = (round(x1 * fx), round(y1 * fy), round((x2 - x1) * fx), round((y2 - y1) * fy))
        cases = [("llama", rect)]
        if width == 6000:
            cases.append(("whole photo", (0, 0, width, height)))
        for name, box in cases:
            propose: dict[str, list[float]] = {}
            refine: dict[str, list[float]] = {}
            x, y, w, h = box
            stroke = Stroke(np.array([[x + 0.45 * w, y + 0.55 * h]]), 0.01 * w, "fg")
            for _ in range(repeats):
                with timed(propose):
                    first = grabcut(photo, box)
                with timed(refine):
                    grabcut(photo, box, strokes=[stroke], previous=first)
            print(
                f"| {width}x{height} ({width * height / 1e6:.1f} MP) | {name} {w}x{h} "
                f"| {statistics.median(propose['wall']):.3f} / "
                f"{statistics.median(propose['cpu']):.3f} "
                f"| {statistics.median(refine['wall']):.3f} / "
                f"{statistics.median(refine['cpu']):.3f} |",
                flush=True,
            )
    print()


def ablation(sets: dict[str, list[Sample]]) -> None:
    """The ablation section (bench_grabcut_ablation.py, which imports this module)."""
    from bench_grabcut_ablation import ablation as run

    run(sets)


SECTIONS: dict[str, Callable[..., None]] = {
    "quality": quality,
    "strokes": simulated_strokes,
    "scribbles": scribbles,
    "speed": speed,
    "ablation": ablation,
}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--section", action="append", choices=tuple(SECTIONS))
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="fewer horses, one seed, 2 repeats")
    args = parser.parse_args()
    sections = args.section or list(SECTIONS)
    seeds = 1 if args.quick else args.seeds
    last = 20 if args.quick else 60
    print(
        f"`{' '.join(['python', *sys.argv])}` on {platform.node()} ({os.cpu_count()} cores, "
        f"shared), Python {platform.python_version()}, OpenCV {cv2.__version__}, "
        f"load average {os.getloadavg()[0]:.1f} at start\n"
    )
    gc_samples = grabcut_samples()
    test = horse_samples(1, last)
    sets = {"grabcut-13": gc_samples, f"horses 1-{last}": test}
    tuning = {"horses 61-160 (tuning set)": horse_samples(61, 100 if args.quick else 160)}
    big = {
        "grabcut-13 upscaled 4x (1.8-4.9 MP)": upscaled(gc_samples, 4),
        f"horses 1-{last} upscaled 4x": upscaled(test, 4),
    }
    for name in sections:
        start = time.perf_counter()
        if name == "quality":
            quality({**sets, **tuning, **big}, seeds)
        elif name == "strokes":
            simulated_strokes(sets)
        elif name == "scribbles":
            scribbles(gc_samples)
        elif name == "speed":
            speed(2 if args.quick else 5)
        else:
            ablation({**sets, **tuning, **big})
        print(
            f"({name}: {time.perf_counter() - start:.0f} s, load average "
            f"{os.getloadavg()[0]:.1f})\n",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Distance-matrix speed: herdstudio's batched Eq. 1 against OpenCV's extractor, per pair.

Usage (from the repository root; the data lives in ../shared/data)::

    nice python benchmarks/bench_distances.py [--opencv-pairs 400] [--baseline-tree DIR]

MPEG-7 dev silhouettes (``../shared/data/mpeg7-dev``), 100 contour points each. For
N = 60 and N = 200 it times the whole herdstudio matrix (2 worker threads and 1; the
best of 3 runs after an untimed warm-up on 4 masks) and
OpenCV's ``ShapeContextDistanceExtractor`` (the ``method="opencv"`` path, symmetrized:
two calls per pair, 2 worker threads) on the full matrix at N = 60 and on a random
sample of ``--opencv-pairs`` pairs at N = 200, and prints the time per pair and the
speed-up. Then the N = 500 matrix (the 200 shapes, their mirror images and 100 of them
turned by 90 degrees) with its wall time and peak traced memory (tracemalloc).

``--baseline-tree DIR`` (an older checkout, e.g. ``git archive 7b3400f``) also times that
tree's ``distance_matrix`` on the same masks, in a subprocess right after this tree's,
and checks that both give the same matrix (largest difference printed).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np

from herdstudio.core.cut.contours import sample_contour
from herdstudio.core.order.shape_context import distance_matrix
from herdstudio.core.project.disk.imageio import load_mask

DATA = Path(__file__).resolve().parent.parent.parent / "shared" / "data" / "mpeg7-dev"
POINTS = 100


def mpeg7_masks() -> list[np.ndarray]:
    with open(DATA / "labels.csv") as handle:
        rows = list(csv.DictReader(handle))
    return [load_mask(DATA / "shapes" / row["file"]) for row in rows]


def herdstudio_time(masks: list[np.ndarray], workers: int, repeats: int = 3) -> float:
    """The best of ``repeats`` timed runs, after an untimed one on 4 masks (first calls of
    the thread pool, OpenCV and BLAS in the process)."""
    distance_matrix(masks[:4], n_points=POINTS, workers=workers)
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        distance_matrix(masks, n_points=POINTS, workers=workers)
        best = min(best, time.perf_counter() - start)
    return best


def subset_of(masks: list[np.ndarray], n: int) -> list[np.ndarray]:
    return masks[:: len(masks) // n][:n] if n < len(masks) else masks


def baseline_times(tree: str, n: int, out: str) -> tuple[float, float]:
    """Seconds per pair of ``tree``'s distance matrix at N (2 threads, 1 thread), saved."""
    env = dict(os.environ, PYTHONPATH=str(Path(tree).resolve()))
    command = [sys.executable, __file__, "--child", str(n), out]
    done = subprocess.run(command, capture_output=True, text=True, env=env, check=True)
    row = json.loads(done.stdout.strip().splitlines()[-1])
    return row["two"], row["one"]


def child(n: int, out: str) -> None:
    """In the tree on PYTHONPATH: per-pair times at N with 2 and 1 threads, matrix saved."""
    warnings.simplefilter("ignore")
    subset = subset_of(mpeg7_masks(), n)
    pairs = n * (n - 1) // 2
    two = herdstudio_time(subset, 2) / pairs
    one = herdstudio_time(subset, 1) / pairs
    np.save(out, distance_matrix(subset, n_points=POINTS, workers=2))
    print(json.dumps({"two": two, "one": one}))


def opencv_time(masks: list[np.ndarray], pairs: int | None, seed: int = 0) -> tuple[float, int]:
    """Seconds per pair of OpenCV's extractor on all pairs, or on ``pairs`` random pairs."""
    from herdstudio.core.order.pairwise import opencv_matrix  # this tree's (not the baseline's)

    points = np.array([sample_contour(m, POINTS).points_xy for m in masks])
    if pairs is not None:
        rng = np.random.default_rng(seed)
        chosen = set()
        while len(chosen) < pairs:
            i, j = sorted(int(v) for v in rng.choice(len(masks), 2, replace=False))
            chosen.add((i, j))
        subsets = [points[[i, j]] for i, j in sorted(chosen)]
    else:
        subsets = [points]
    count = 0
    start = time.perf_counter()
    for subset in subsets:
        names = [str(k) for k in range(len(subset))]
        opencv_matrix(subset, rotation_invariant=False, workers=2, names=names, progress=None)
        count += len(subset) * (len(subset) - 1) // 2
    return (time.perf_counter() - start) / count, count


def five_hundred(masks: list[np.ndarray]) -> list[np.ndarray]:
    mirrored = [m[:, ::-1] for m in masks]
    turned = [np.ascontiguousarray(np.rot90(m)) for m in masks[:100]]
    return masks + mirrored + turned


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--opencv-pairs", type=int, default=400, help="sampled pairs at N=200")
    parser.add_argument("--baseline-tree", help="an older tree to time in the same run")
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(int(args.child[0]), args.child[1])
        return
    warnings.simplefilter("ignore")  # a few MPEG-7 masks have specks: the largest piece is used
    masks = mpeg7_masks()
    print(f"machine: {os.cpu_count()} cores (shared with other work), {POINTS} points per mask")
    print(f"load average at start: {os.getloadavg()[0]:.1f}")
    print()
    base = " | baseline, 2 threads | baseline, 1 thread | baseline speed-up | max diff" * bool(
        args.baseline_tree
    )
    print(
        "| N | pairs | herdstudio, 2 threads | herdstudio, 1 thread | OpenCV (pairs timed) "
        f"| speed-up (2 threads){base} |"
    )
    print("|---|---|---|---|---|---|" + "---|---|---|---|" * bool(args.baseline_tree))
    for n in (60, 200):
        subset = subset_of(masks, n)
        pairs = n * (n - 1) // 2
        two = herdstudio_time(subset, 2) / pairs
        one = herdstudio_time(subset, 1) / pairs
        extra = ""
        if args.baseline_tree:
            with tempfile.TemporaryDirectory() as folder:
                saved = os.path.join(folder, "matrix.npy")
                old_two, old_one = baseline_times(args.baseline_tree, n, saved)
                mine = distance_matrix(subset, n_points=POINTS, workers=2)
                diff = float(np.abs(np.load(saved) - mine).max())
        per_pair, timed = opencv_time(subset, None if n <= 60 else args.opencv_pairs)
        if args.baseline_tree:
            extra = (
                f" | {old_two * 1e6:.1f} µs | {old_one * 1e6:.1f} µs | "
                f"{per_pair / old_two:.0f}x | {diff:.1e}"
            )
        print(
            f"| {n} | {pairs} | {two * 1e6:.1f} µs | {one * 1e6:.1f} µs | "
            f"{per_pair * 1e3:.2f} ms ({timed}) | {per_pair / two:.0f}x{extra} |",
            flush=True,
        )
    big = five_hundred(masks)
    tracemalloc.start()
    start = time.perf_counter()
    distance_matrix(big, n_points=POINTS)
    seconds = time.perf_counter() - start
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    pairs = len(big) * (len(big) - 1) // 2
    print()
    print(
        f"N = {len(big)}: {seconds:.1f} s for {pairs} pairs ({seconds / pairs * 1e6:.1f} µs "
        f"per pair), peak traced memory {peak / 2**20:.0f} MB"
    )


if __name__ == "__main__":
    main()

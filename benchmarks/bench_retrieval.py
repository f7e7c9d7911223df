"""Retrieval quality: MPEG-7 bull's-eye (top 40) of herdstudio's options and of OpenCV.

Usage (from the repository root; the data lives in ../shared/data)::

    nice python benchmarks/bench_retrieval.py [--opencv-cache FILE.npy]

For each of the 200 dev silhouettes (10 classes x 20), the score counts how many of the
20 shapes of its class are among its 40 nearest (itself included), over 200 x 20. The
published full-set anchors (1400 shapes: shape contexts 76.51%, IDSC 85.40%) are for a
harder task; this 200-shape subset is not comparable with them.

OpenCV's ``ShapeContextDistanceExtractor`` on the same 100 points takes about 10 minutes
on 2 cores for the 19,900 pairs; ``--opencv-cache`` saves its matrix on the first run
and reuses it after (the file is checked against the shape count).
"""

from __future__ import annotations

import argparse
import csv
import time
import warnings
from pathlib import Path

import numpy as np

from herdstudio.core.cut.contours import sample_contour
from herdstudio.core.order.shape_context import counts_matrix, distance_matrix, shape_context_counts
from herdstudio.core.project.disk.imageio import load_mask

DATA = Path(__file__).resolve().parent.parent.parent / "shared" / "data" / "mpeg7-dev"

VARIANTS: list[tuple[str, dict]] = [
    ("default: euclidean, 5x12 bins, 100 points", {}),
    ("chi-square", {"cost": "chi-square"}),
    ("hellinger", {"cost": "hellinger"}),
    ("50 points", {"points": 50}),
    ("200 points", {"points": 200}),
    ("5x16 bins", {"n_angular": 16}),
    ("6x12 bins", {"n_radial": 6}),
    ("4x12 bins, inner radius 0.2 (OpenCV's bins)", {"n_radial": 4, "r_inner": 0.2}),
    ("rotation invariant", {"rotation_invariant": True}),
    ("rotation invariant, hellinger", {"rotation_invariant": True, "cost": "hellinger"}),
    ("rotation invariant, chi-square", {"rotation_invariant": True, "cost": "chi-square"}),
]


def load() -> tuple[list[np.ndarray], np.ndarray]:
    with open(DATA / "labels.csv") as handle:
        rows = list(csv.DictReader(handle))
    masks = [load_mask(DATA / "shapes" / row["file"]) for row in rows]
    return masks, np.array([row["class"] for row in rows])


def bullseye(matrix: np.ndarray, labels: np.ndarray, top: int = 40) -> float:
    """Share of each shape's class found among its ``top`` nearest, over all shapes."""
    per_class = int((labels == labels[0]).sum())
    hits = 0
    for i, row in enumerate(matrix):
        nearest = np.argsort(row, kind="stable")[:top]
        hits += int((labels[nearest] == labels[i]).sum())
    return hits / (len(labels) * per_class)


def variant_matrix(masks: list[np.ndarray], options: dict) -> np.ndarray:
    options = dict(options)
    points = options.pop("points", 100)
    cost = options.pop("cost", "euclidean")
    contour = np.array([sample_contour(m, points).points_xy for m in masks])
    return counts_matrix(shape_context_counts(contour, **options), cost=cost)


def opencv_matrix(masks: list[np.ndarray], cache: Path | None) -> tuple[np.ndarray, str]:
    if cache is not None and cache.exists():
        matrix = np.load(cache, allow_pickle=False)
        if matrix.shape == (len(masks), len(masks)):
            return matrix, f"cached in {cache}"
    start = time.perf_counter()
    matrix = distance_matrix(masks, method="opencv", n_points=100, workers=2)
    seconds = time.perf_counter() - start
    if cache is not None:
        np.save(cache, matrix, allow_pickle=False)
    return matrix, f"{seconds:.0f} s"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--opencv-cache", type=Path, help="save/reuse OpenCV's matrix here")
    args = parser.parse_args()
    warnings.simplefilter("ignore")  # a few masks have specks: the largest piece is used
    masks, labels = load()
    print("| distance | bull's-eye (top 40 of 200) | matrix time |")
    print("|---|---|---|")
    matrix, note = opencv_matrix(masks, args.opencv_cache)
    print(
        f"| OpenCV ShapeContextDistanceExtractor (baseline) | {bullseye(matrix, labels):.2%} "
        f"| {note} |"
    )
    for name, options in VARIANTS:
        start = time.perf_counter()
        matrix = variant_matrix(masks, options)
        seconds = time.perf_counter() - start
        print(f"| herdstudio {name} | {bullseye(matrix, labels):.2%} | {seconds:.1f} s |")


if __name__ == "__main__":
    main()

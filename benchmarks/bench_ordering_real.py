"""Ordering real motion: shuffled frames of known order, recovered by ``order_cycle``.

Usage (from the repository root; the data lives in ../shared/data)::

    nice python benchmarks/bench_ordering_real.py

1. Muybridge gallop cut-outs (``muybridge/gallop-horse-cutout``, 13 frames of one
   stride), shuffled, ordered as a full cycle. Score: the share of the recovered cycle's
   steps (closing step included) that go forward by less than half the cycle, in the
   dominant direction (1.0 = every step a small step the same way round). Also the
   12-frame plate example (``examples/muybridge-gallop``) with the same score.
2. DAVIS 2016 walking animals (bear, camel, elephant, dog): windows of 8 frames at
   stride 3, one window every 12 frames, shuffled, ordered as a half cycle. Score:
   |Kendall tau| between the recovered order and the true frame order (over the frames
   the path keeps), averaged over the windows of each sequence.

Each is run with herdstudio's distances (the default, and Hellinger) and, as the
baseline, OpenCV's ShapeContextDistanceExtractor; the optimizer is the default one.
Shuffles use fixed seeds.
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np
from scipy.stats import kendalltau

from herdstudio.core.order.path.motion import order_cycle
from herdstudio.core.order.shape_context import distance_matrix
from herdstudio.core.project.disk.imageio import load_mask
from herdstudio.core.project.disk.io import load_project

REPO = Path(__file__).resolve().parent.parent
DATA = REPO.parent / "shared" / "data"
SEQUENCES = ("bear", "camel", "elephant", "dog")
DISTANCES = {
    "herdstudio": {},
    "herdstudio hellinger": {"cost": "hellinger"},
    "OpenCV (baseline)": {"method": "opencv"},
}


def forward_share(order: list[int], period: int) -> float:
    """Share of cycle steps moving forward by less than half the period, dominant way."""
    steps = [(b - a) % period for a, b in zip(order, order[1:] + order[:1], strict=True)]
    forward = sum(0 < s < period / 2 for s in steps)
    backward = sum(0 < period - s < period / 2 for s in steps)
    return max(forward, backward) / len(steps)


def ordered(masks: list[np.ndarray], kind: str, options: dict, seed: int) -> tuple[list[int], int]:
    """The recovered order of shuffled masks, as true indices, and the outlier count."""
    shuffle = np.random.default_rng(seed).permutation(len(masks))
    matrix = distance_matrix([masks[i] for i in shuffle], **options)
    result = order_cycle(matrix, cycle=kind, rng=seed)
    return [int(shuffle[i]) for i in result.order], len(result.outliers)


def gallops() -> dict[str, list[np.ndarray]]:
    folder = DATA / "muybridge" / "gallop-horse-cutout"
    cutouts = [load_mask(p) for p in sorted(folder.glob("horse_*.png"))]
    project = load_project(REPO / "examples" / "muybridge-gallop")
    plate = [s.oriented_mask() for s in project.snapshots.values()]
    return {"gallop cut-outs (13)": cutouts, "gallop plate example (12)": plate}


def windows(sequence: str) -> list[list[np.ndarray]]:
    files = sorted((DATA / "davis-animals" / "Annotations" / "480p" / sequence).glob("*.png"))
    masks = [load_mask(p) for p in files]
    span = 7 * 3 + 1
    return [masks[s : s + span : 3] for s in range(0, len(masks) - span + 1, 12)]


def main() -> None:
    warnings.simplefilter("ignore")  # masks with specks: the largest piece is used
    start = time.perf_counter()
    names = list(DISTANCES)
    print("Full cycles (score: forward share; frames kept / outliers)")
    print()
    print("| data | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    for label, masks in gallops().items():
        cells = []
        for options in DISTANCES.values():
            order, outliers = ordered(masks, "full", options, seed=0)
            share = forward_share(order, len(masks))
            cells.append(f"{share:.2f} ({len(order)} / {outliers})")
        print(f"| {label} | " + " | ".join(cells) + " |")
    print()
    print("Half cycles on DAVIS windows (score: mean |Kendall tau|; windows)")
    print()
    print("| sequence | windows | " + " | ".join(names) + " |")
    print("|---|---|" + "---|" * len(names))
    totals = {name: [] for name in names}
    for sequence in SEQUENCES:
        groups = windows(sequence)
        cells = []
        for name, options in DISTANCES.items():
            taus = []
            for k, window in enumerate(groups):
                order, _ = ordered(window, "half", options, seed=k)
                taus.append(abs(kendalltau(np.arange(len(order)), order).statistic))
            totals[name] += taus
            cells.append(f"{np.mean(taus):.3f}")
        print(f"| {sequence} | {len(groups)} | " + " | ".join(cells) + " |")
    means = [f"**{np.mean(totals[name]):.3f}**" for name in names]
    print(f"| all | {len(totals[names[0]])} | " + " | ".join(means) + " |")
    print()
    print(f"total time {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()

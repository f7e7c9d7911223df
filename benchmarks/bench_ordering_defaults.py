"""Choosing the ordering defaults by a protocol that keeps data aside.

Usage (from the repository root; the data lives in ../shared/data)::

    nice python benchmarks/bench_ordering_defaults.py

Protocol (fixed before looking at any held-out number):

- candidates: per-point cost euclidean / hellinger, each with and without rotation
  invariance (100 points, 5 x 12 bins: the other shape options moved retrieval by less
  than a point in bench_retrieval.py);
- tuning data: MPEG-7 dev classes bird, horse, elephant, camel, cattle (bull's-eye,
  top 40 within those 100 shapes) and the DAVIS walking windows of bear and camel
  (mean |Kendall tau|, windows as in bench_ordering_real.py);
- the chosen default maximises the mean of the two tuning scores, among candidates
  that keep the gallop example a perfect cycle (forward share 1.0) and keep the
  orientation (a herd shares one orientation, and a flipped or upside-down snapshot is
  a cue the ordering needs: rotation invariance stays an option, not a default; this
  eligibility rule was added after a first run, see RESULTS.md);
- held out, only reported: MPEG-7 dev classes deer, dog, chicken, bat, lizzard and the
  DAVIS windows of elephant and dog. (The full MPEG-7 hold-out is measured separately.)
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.stats import kendalltau

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench_ordering_real import forward_share, gallops, ordered, windows  # noqa: E402
from bench_retrieval import bullseye, load  # noqa: E402

from herdstudio.core.order.shape_context import distance_matrix  # noqa: E402

TUNE_CLASSES = ("bird", "horse", "elephant", "camel", "cattle")
HELD_CLASSES = ("deer", "dog", "chicken", "bat", "lizzard")
TUNE_SEQUENCES = ("bear", "camel")
HELD_SEQUENCES = ("elephant", "dog")
CANDIDATES = {
    "euclidean": {"cost": "euclidean"},
    "hellinger": {"cost": "hellinger"},
    "euclidean, rotation invariant": {"cost": "euclidean", "rotation_invariant": True},
    "hellinger, rotation invariant": {"cost": "hellinger", "rotation_invariant": True},
}


def retrieval(masks, labels, classes, options) -> float:
    keep = np.isin(labels, classes)
    chosen = [m for m, k in zip(masks, keep, strict=True) if k]
    return bullseye(distance_matrix(chosen, **options), labels[keep])


def walking(sequences, options) -> float:
    taus = []
    for sequence in sequences:
        for k, window in enumerate(windows(sequence)):
            order, _ = ordered(window, "half", options, seed=k)
            taus.append(abs(kendalltau(np.arange(len(order)), order).statistic))
    return float(np.mean(taus))


def main() -> None:
    warnings.simplefilter("ignore")  # masks with specks: the largest piece is used
    start = time.perf_counter()
    masks, labels = load()
    plates = gallops()
    rows = {}
    for name, options in CANDIDATES.items():
        gallop = min(
            forward_share(ordered(m, "full", options, seed=0)[0], len(m)) for m in plates.values()
        )
        tune = (retrieval(masks, labels, TUNE_CLASSES, options), walking(TUNE_SEQUENCES, options))
        rows[name] = (gallop, *tune, float(np.mean(tune)))
    eligible = [
        n for n, r in rows.items() if r[0] == 1.0 and not CANDIDATES[n].get("rotation_invariant")
    ]
    chosen = max(eligible, key=lambda n: rows[n][3])
    print(
        "| candidate | gallop | tune bull's-eye | tune DAVIS tau | tune mean "
        "| held-out bull's-eye | held-out DAVIS tau |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, (gallop, bull, tau, mean) in rows.items():
        options = CANDIDATES[name]
        held_bull = retrieval(masks, labels, HELD_CLASSES, options)
        held_tau = walking(HELD_SEQUENCES, options)
        mark = " (chosen)" if name == chosen else ""
        print(
            f"| {name}{mark} | {gallop:.2f} | {100 * bull:.1f}% | {tau:.3f} | {mean:.3f} "
            f"| {100 * held_bull:.1f}% | {held_tau:.3f} |"
        )
    print(f"\nchosen by the tuning data: {chosen}; total time {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()

"""Linking two views of a 3-D-consistent motion: the shared-observable link against Eq. 8.

A goose beats its wings by a known periodic 3-D pose (tests/link_synth.py); its
silhouettes along side, top and front are fitted by the real fitter at 24 phases of the
beat. For side+top and side+front, for cycle lengths 12/12, 12/8 and 8/12 (resampled to
12), and for every one of the 12 shifts in both directions, the second view's cycle is
cut from those fits starting at the shift (backwards for the reversed direction) and
linked to the first view's; a link is right when it gives back the known shift AND
direction. Baseline in the same run: the report's Eq. 8 (``method="report"``).

    nice python benchmarks/bench_link.py [--budget 5000]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tests"))

from link_synth import fitted_cycle, goose  # noqa: E402

from herdstudio.core.pose.linking import ViewCycle, link_views  # noqa: E402

GRID = 24  # fitted phases: k / 24 covers every frame of 8- and 12-frame cycles at 12 shifts
LENGTHS = ((12, 12), (12, 8), (8, 12))


def cycle_phases(length: int, shift: int, backwards: bool) -> list[int]:
    """Grid indices of a ``length``-frame cycle starting at shift/12, forwards or backwards."""
    step = GRID // length
    start = shift * GRID // 12
    return [(start + (-k if backwards else k) * step) % GRID for k in range(length)]


def expected(shift: int, backwards: bool) -> tuple[int, bool]:
    """The link that pairs equal phases: frame i with frame (i - shift) or (shift - i)."""
    return (shift, True) if backwards else ((-shift) % 12, False)


def run_case(template, fits, first, second, lengths, method):
    """Right links out of 24, ambiguous ones, and the confidences."""
    length_a, length_b = lengths
    a = ViewCycle(template, first, [fits[first][k] for k in cycle_phases(length_a, 0, False)])
    right, ambiguous, confidences = 0, 0, []
    for backwards in (False, True):
        for shift in range(12):
            poses = [fits[second][k] for k in cycle_phases(length_b, shift, backwards)]
            result = link_views(a, ViewCycle(template, second, poses), method=method, length=12)
            right += (result.shift, result.reversed) == expected(shift, backwards)
            ambiguous += result.ambiguous
            confidences.append(result.confidence)
    return right, ambiguous, np.array(confidences), result.method


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=5000, help="fit budget (IoU evaluations)")
    args = parser.parse_args()
    template = goose()
    started = time.perf_counter()
    fits = {
        axis: fitted_cycle(template, axis, [k / GRID for k in range(GRID)], budget=args.budget)
        for axis in ("side", "top", "front")
    }
    seconds = time.perf_counter() - started
    print(f"{3 * GRID} fits (budget {args.budget}) in {seconds:.1f} s\n")
    print(
        "| views | lengths | method | right (shift and direction) | ambiguous |"
        " confidence median | min |"
    )
    print("|---|---|---|---|---|---|---|")
    for second in ("top", "front"):
        for lengths in LENGTHS:
            for method in ("auto", "report"):
                right, ambiguous, conf, used = run_case(
                    template, fits, "side", second, lengths, method
                )
                name = "shared (new)" if used == "shared" else "Eq. 8 (report)"
                print(
                    f"| side+{second} | {lengths[0]}/{lengths[1]} | {name} | {right}/24 |"
                    f" {ambiguous}/24 | {np.median(conf):.3f} | {conf.min():.3f} |"
                )


if __name__ == "__main__":
    main()

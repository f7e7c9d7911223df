"""Linking two views of a 3-D-consistent motion: the shared-observable link against Eq. 8.

A goose beats its wings by a known periodic 3-D pose (tests/link_synth.py); its
silhouettes along side, top and front are fitted by the real fitter at 24 phases of the
beat. For side+top and side+front, for cycle lengths 12/12, 12/8 and 8/12 (resampled to
12), and for every one of the 12 shifts in both directions, the second view's cycle is
cut from those fits starting at the shift (backwards for the reversed direction) and
linked to the first view's; a link is right when it gives back the known shift AND
direction. Baselines in the same run: the shared link on the fitted joints alone (no
silhouettes) and the report's Eq. 8 (``method="report"``). Then the
3-D composition (``compose.compose_rotations``) of each phase's side fit with the other
view's: the mean 3-D joint error against the known pose, against the rest pose and the
side fit alone as baselines.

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

from factories.link_synth import fitted_views, goose, true_pose  # noqa: E402

from herdstudio.core.pose.compose import (  # noqa: E402
    combine_rotations,
    compose_rotations,
    tilt_weights,
)
from herdstudio.core.pose.kinematics import forward_kinematics, pose_array  # noqa: E402
from herdstudio.core.pose.linking import link_views  # noqa: E402
from herdstudio.core.pose.linking_shared import body_length  # noqa: E402
from herdstudio.core.pose.view_axes import view_axis_vector  # noqa: E402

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


METHODS = (
    ("shared, silhouettes (new default)", "shared", True),
    ("shared, fitted joints", "shared", False),
    ("Eq. 8 (report)", "report", False),
)


def run_case(template, fits, first, second, lengths, method, silhouettes):
    """Right links out of 24, ambiguous ones, and the confidences."""
    length_a, length_b = lengths
    frames_a = cycle_phases(length_a, 0, False)
    a = fits[first].cycle(template, first, frames_a, silhouettes=silhouettes)
    right, ambiguous, confidences = 0, 0, []
    for backwards in (False, True):
        for shift in range(12):
            frames = cycle_phases(length_b, shift, backwards)
            b = fits[second].cycle(template, second, frames, silhouettes=silhouettes)
            result = link_views(a, b, method=method, length=12)
            right += (result.shift, result.reversed) == expected(shift, backwards)
            ambiguous += result.ambiguous
            confidences.append(result.confidence)
    return right, ambiguous, np.array(confidences)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=5000, help="fit budget (IoU evaluations)")
    args = parser.parse_args()
    template = goose()
    started = time.perf_counter()
    phases = [k / GRID for k in range(GRID)]
    fits = {
        axis: fitted_views(template, axis, phases, budget=args.budget)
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
            for name, method, silhouettes in METHODS:
                right, ambiguous, conf = run_case(
                    template, fits, "side", second, lengths, method, silhouettes
                )
                print(
                    f"| side+{second} | {lengths[0]}/{lengths[1]} | {name} | {right}/24 |"
                    f" {ambiguous}/24 | {np.median(conf):.3f} | {conf.min():.3f} |"
                )
    composition_errors(template, fits)


def composition_errors(template, fits) -> None:
    """Mean 3-D joint error (body lengths, root-relative) of rest, side alone and composed."""
    scale = body_length(template)

    def error(pose, phase):
        got, true = (
            forward_kinematics(template, pose),
            forward_kinematics(template, true_pose(phase)),
        )
        return np.linalg.norm((got - got[0]) - (true - true[0]), axis=1).mean() / scale

    def named(rotations):
        return {n: tuple(q) for n, q in zip(template.names, rotations, strict=True)}

    print("\n| 3-D pose from | mean joint error (body lengths) |\n|---|---|")
    phases = [k / GRID for k in range(GRID)]
    rows = {"rest pose": [error(None, p) for p in phases]}
    rows["side fit alone"] = [error(fits["side"].poses[k], p) for k, p in enumerate(phases)]
    for second in ("top", "front"):
        arrays = [
            np.array([pose_array(template, fits[v].poses[k]) for k in range(GRID)])
            for v in ("side", second)
        ]
        axes = [view_axis_vector(v) for v in ("side", second)]
        weights = np.array([tilt_weights(template, v) for v in ("side", second)])
        rows[f"side + {second}, product (before)"] = _errors(
            compose_rotations(*arrays), error, named, phases
        )
        rows[f"side + {second}, combined (default)"] = _errors(
            combine_rotations(*arrays, axes, weights), error, named, phases
        )
    for name, values in rows.items():
        print(f"| {name} | {np.mean(values):.4f} |")


def _errors(rotations, error, named, phases) -> list[float]:
    return [error(named(rotations[k]), p) for k, p in enumerate(phases)]


if __name__ == "__main__":
    main()

"""Skeleton fitting: IoU and time of the default search against the report's random search.

Usage (from the repository root; the real data lives in ../shared/data)::

    nice python benchmarks/bench_fitting.py [--quick] [--sheet benchmarks/fitting_contact_sheet.png]

Prints markdown tables:

1. the 13 Muybridge gallop cut-outs with the horse template, ``default`` against
   ``random`` at equal IoU-evaluation budgets (median/mean/min IoU, total seconds);
2. other real silhouettes at the default budget: Weizmann horses (horse), DAVIS
   elephant masks (elephant), Muybridge eagle frames (goose), MPEG-7 dogs (quadruped);
3. synthetic ground truth: each built-in template drawn in random plausible poses
   (each joint within its limits and within 20 degrees of rest) and fitted from rest.

``--sheet`` saves a contact sheet of the gallop fits (Muybridge, public domain):
grey = silhouette missed, green = covered, red = drawn off the silhouette.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from pathlib import Path

import cv2
import numpy as np

from herdstudio.core.pose.fitting import DEFAULT_BUDGET, fit_pose
from herdstudio.core.pose.kinematics import Placement, skeleton_2d
from herdstudio.core.pose.planar import PlanarChain
from herdstudio.core.pose.render import render_skeleton
from herdstudio.core.pose.template_json import load_template
from herdstudio.core.project.disk.imageio import load_mask

DATA = Path(__file__).resolve().parent.parent.parent / "shared" / "data"


def gallop_masks() -> list[np.ndarray]:
    folder = DATA / "muybridge" / "gallop-horse-cutout"
    return [load_mask(p) for p in sorted(folder.glob("horse_*.png"))]


def other_sets(quick: bool) -> dict[str, tuple[str, list[np.ndarray]]]:
    """name -> (template, masks) for the real silhouettes other than the gallop."""
    step = 3 if quick else 1
    weizmann = sorted((DATA / "weizmann-horse" / "figure_ground").glob("horse*.jpg"))[:30:step]
    elephant = sorted((DATA / "davis-animals" / "Annotations" / "480p" / "elephant").glob("*.png"))
    eagle = sorted((DATA / "muybridge" / "eagle-takeoff-flight" / "frames").glob("*.png"))
    dogs = sorted((DATA / "mpeg7-dev" / "shapes").glob("dog-*.gif"))
    return {
        "Weizmann horses (first 30)": ("horse", [load_mask(p) for p in weizmann]),
        "DAVIS elephant (every 8th frame)": ("elephant", [load_mask(p) for p in elephant[::8]]),
        "Muybridge eagle (10 frames)": ("goose", [load_mask(p) for p in eagle[::step]]),
        "MPEG-7 dogs (20)": ("quadruped", [_gif(p) for p in dogs[::step]]),
    }


def _gif(path: Path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("L")) > 0


def run(template, masks, *, method="default", budget=DEFAULT_BUDGET):
    """(IoUs, total seconds, results) of fitting every mask."""
    results, started = [], time.perf_counter()
    for mask in masks:
        results.append(fit_pose(template, mask, axis="side", method=method, budget=budget, rng=0))
    return [r.iou for r in results], time.perf_counter() - started, results


def _row(label, ious, seconds) -> str:
    return (
        f"| {label} | {np.median(ious):.3f} | {np.mean(ious):.3f} | {np.min(ious):.3f} "
        f"| {seconds:.1f} |"
    )


def gallop_table(budgets: list[int]) -> tuple[list[str], list]:
    template, masks = load_template("horse"), gallop_masks()
    lines = [
        "| method, budget | median IoU | mean IoU | min IoU | seconds (13 fits) |",
        "|---|---|---|---|---|",
    ]
    default_results = None
    for budget in budgets:
        for method in ("random", "default"):
            ious, seconds, results = run(template, masks, method=method, budget=budget)
            lines.append(_row(f"{method}, {budget}", ious, seconds))
            print(lines[-1], file=sys.stderr, flush=True)
            if method == "default" and budget == DEFAULT_BUDGET:
                default_results = results
    return lines, default_results


def others_table(quick: bool) -> list[str]:
    lines = [
        "| silhouettes | template | n | median IoU | mean IoU | min IoU | seconds |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, (name, masks) in other_sets(quick).items():
        ious, seconds, _ = run(load_template(name), masks)
        lines.append(
            f"| {label} | {name} | {len(masks)} | {np.median(ious):.3f} "
            f"| {np.mean(ious):.3f} | {np.min(ious):.3f} | {seconds:.1f} |"
        )
        print(lines[-1], file=sys.stderr, flush=True)
    return lines


def synthetic_table(poses: int, budgets: list[int]) -> list[str]:
    lines = [
        "| template | budget | poses | IoU >= 0.95 | median IoU | min IoU | s per fit |",
        "|---|---|---|---|---|---|---|",
    ]
    for name in ("horse", "goose", "elephant", "quadruped"):
        template = load_template(name)
        rng = np.random.default_rng(2024)
        cases = [_synthetic_case(template, rng) for _ in range(poses)]
        for budget in budgets:
            started = time.perf_counter()
            ious = [fit_pose(template, m, budget=budget, rng=0).iou for m in cases]
            per_fit = (time.perf_counter() - started) / poses
            lines.append(
                f"| {name} | {budget} | {poses} | {np.mean(np.array(ious) >= 0.95):.0%} "
                f"| {np.median(ious):.3f} | {np.min(ious):.3f} | {per_fit:.2f} |"
            )
            print(lines[-1], file=sys.stderr, flush=True)
    return lines


def _synthetic_case(template, rng) -> np.ndarray:
    chain = PlanarChain(template, "side")
    theta = np.zeros(len(template.names))
    for j in range(len(theta)):
        if chain.has_children[j] and chain.hi[j] > chain.lo[j]:
            theta[j] = rng.uniform(
                max(chain.lo[j], -math.radians(20)), min(chain.hi[j], math.radians(20))
            )
    extent = np.abs(chain.positions(theta)).max()
    placement = Placement(300, 220, 170 / extent, bool(rng.integers(2)))
    return render_skeleton(template, chain.pose(theta), "side", placement, (440, 600))


def contact_sheet(path: Path, masks: list[np.ndarray], results: list) -> None:
    """A small grid of overlays, 4 columns, each tile 200 x 150."""
    from herdstudio.core.project.disk.atomic import atomic_save_png

    template = load_template("horse")
    tiles = []
    for mask, result in zip(masks, results, strict=True):
        drawn = render_skeleton(template, result.pose, "side", result.placement, mask.shape)
        image = np.zeros((*mask.shape, 3), np.uint8)
        image[mask] = (110, 110, 110)
        image[drawn & mask] = (80, 190, 80)
        image[drawn & ~mask] = (210, 60, 60)
        points = result.placement.apply(skeleton_2d(template, result.pose, "side"))
        for j, parent in enumerate(template.parents):
            if parent >= 0 and template.widths[j] > 0:
                a, b = (tuple(int(v) for v in np.rint(points[k])) for k in (parent, j))
                cv2.line(image, a, b, (255, 230, 0), 1, cv2.LINE_AA)
        tile = cv2.resize(image, (200, 150), interpolation=cv2.INTER_AREA)
        cv2.putText(
            tile,
            f"{result.iou:.3f}",
            (4, 14),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.45,
            (255, 255, 255),
            1,
            cv2.LINE_AA,
        )
        tiles.append(tile)
    while len(tiles) % 4:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.hstack(tiles[i : i + 4]) for i in range(0, len(tiles), 4)]
    atomic_save_png(path, np.vstack(rows))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer budgets, poses and masks")
    parser.add_argument("--sheet", type=Path, help="save the gallop contact sheet here")
    args = parser.parse_args()
    if not DATA.is_dir():
        print(f"real data not found at {DATA}", file=sys.stderr)
        return 1
    budgets = [1000, DEFAULT_BUDGET] if args.quick else [1000, 2500, DEFAULT_BUDGET, 10000]
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, "
        f"load average {os.getloadavg()[0]:.1f} at the start; python {platform.python_version()}"
    )
    print("\n## Gallop cut-outs (13), horse template: default vs random at equal budgets\n")
    gallop, results = gallop_table(budgets)
    print("\n".join(gallop))
    if args.sheet and results is not None:
        contact_sheet(args.sheet, gallop_masks(), results)
    print(f"\n## Other real silhouettes, default method, budget {DEFAULT_BUDGET}\n")
    print("\n".join(others_table(args.quick)))
    print("\n## Synthetic ground truth (random plausible poses, fitted from rest)\n")
    poses = 4 if args.quick else 10
    print(
        "\n".join(
            synthetic_table(poses, [DEFAULT_BUDGET] if args.quick else [DEFAULT_BUDGET, 8000])
        )
    )
    print(f"\nload average {os.getloadavg()[0]:.1f} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

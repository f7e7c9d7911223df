"""Rebuild this example project from Muybridge's 12-frame gallop plate.

    python examples/muybridge-gallop/make_example.py [--plate PATH] [--overlay OUT.png]

The plate (public domain; see ATTRIBUTION.md) holds 12 numbered photographs in 2 rows
of 6, separated by dark gutters. Each horse (with its rider, who is attached) is cut
out by thresholding against the cell's own background, then cleaned: the ground strip
is cut off, thin vertical posts of the backdrop and small specks are removed, small
holes filled, and the largest piece kept. The masks were checked by eye on the overlay
(``--overlay``). The project gets one view (``side``) and snapshots ``f01`` .. ``f12``
in the plate's order; frame 7 (legs gathered under the belly) is farther from its
neighbours than the report's outlier rule allows, so it is pinned into the cycle, as a
user would do after looking at the result. The distances and the cycle are computed and
saved with the project.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np
from scipy import ndimage as ndi

from herdstudio.core.order.ordering import compute_cycle, compute_distances
from herdstudio.core.project.disk.atomic import atomic_save_png
from herdstudio.core.project.disk.imageio import load_image
from herdstudio.core.project.disk.io import new_project, save_project
from herdstudio.core.project.model import OrderingConstraints, Snapshot

HERE = Path(__file__).resolve().parent
PLATE = HERE.parents[2] / "shared" / "data" / "muybridge" / "plates" / "horse_gallop_12frames.jpg"
GUTTER = 90
"""Mean gray below which a column or row of the plate is a dark gutter."""


def _runs(indices: np.ndarray) -> list[tuple[int, int]]:
    """Consecutive runs ``(first, last)`` in a sorted index array."""
    if len(indices) == 0:
        return []
    breaks = np.flatnonzero(np.diff(indices) > 1)
    starts = np.concatenate([[indices[0]], indices[breaks + 1]])
    ends = np.concatenate([indices[breaks], [indices[-1]]])
    return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True)]


def find_cells(gray: np.ndarray) -> list[tuple[int, int, int, int]]:
    """The plate's photographs as (x, y, w, h), row by row, left to right."""
    rows = _runs(np.flatnonzero(gray.mean(axis=1) < GUTTER))
    columns = _runs(np.flatnonzero(gray.mean(axis=0) < GUTTER))
    cells = []
    for (_, top), (bottom, _) in zip(rows[:-1], rows[1:], strict=True):
        band = gray[top + 1 : bottom].mean(axis=0)
        edges = []
        for a, b in columns:  # each gutter, refined within this row of photographs
            lo, hi = max(0, a - 25), min(len(band), b + 26)
            dark = np.flatnonzero(band[lo:hi] < GUTTER) + lo
            edges.append((int(dark.min()), int(dark.max())) if len(dark) else (a, b))
        for (_, left), (right, _) in zip(edges[:-1], edges[1:], strict=True):
            cells.append((left + 1, top + 1, right - left - 1, bottom - top - 1))
    return cells


def ground_row(cell: np.ndarray) -> int:
    """The first row of the dark ground strip at the bottom of a photograph."""
    h = len(cell)
    medians = np.median(cell, axis=1)
    level = np.median(medians[int(0.55 * h) : int(0.8 * h)])
    start = int(0.8 * h)
    low = medians[start:] < 0.9 * level
    run = np.flatnonzero(low[:-2] & low[1:-1] & low[2:])
    return start + int(run[0]) if len(run) else h


def cut_horse(cell: np.ndarray) -> np.ndarray:
    """The horse and rider of one photograph (gray uint8) as a bool mask."""
    h = len(cell)
    square = cv2.getStructuringElement(cv2.MORPH_RECT, (121, 121))
    background = cv2.GaussianBlur(cv2.morphologyEx(cell, cv2.MORPH_CLOSE, square), (0, 0), 15)
    darker = np.clip(background.astype(float) - cell, 0, 255).astype(np.uint8)
    ground = ground_row(cell)
    otsu, _ = cv2.threshold(darker[: ground - 3], 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    mask = (darker > 0.85 * otsu).astype(np.uint8)
    mask[ground - 2 :] = 0
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    near_ground = slice(max(0, ground - 30), ground)  # track texture touching the hooves
    mask[near_ground] = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((11, 1), np.uint8))[
        near_ground
    ]
    posts = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((h // 3, 1), np.uint8))
    posts = cv2.dilate(posts, np.ones((1, 5), np.uint8))
    wide = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((1, 11), np.uint8))
    mask = mask & ~(posts & ~wide)  # a post is kept only where it is behind the body
    disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (9, 9))
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, disk)  # whip, reins, the rider's head
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    horse = labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    holes, n_holes = ndi.label(ndi.binary_fill_holes(horse) & ~horse)
    sizes = ndi.sum(np.ones_like(holes), holes, range(1, n_holes + 1))
    return horse | np.isin(holes, 1 + np.flatnonzero(sizes < 400))


def overlay(image: np.ndarray, snapshots: list[Snapshot]) -> np.ndarray:
    """The plate with each mask tinted red and outlined, at half size, for checking by eye."""
    out = image.copy()
    for snap in snapshots:
        x, y, w, h = snap.bbox
        region = out[y : y + h, x : x + w]
        region[snap.mask] = (0.5 * region[snap.mask] + [127, 0, 0]).astype(np.uint8)
        outline, _ = cv2.findContours(
            snap.mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE
        )
        cv2.drawContours(region, outline, -1, (255, 0, 0), 3)
    return cv2.resize(out, (out.shape[1] // 2, out.shape[0] // 2), interpolation=cv2.INTER_AREA)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plate", type=Path, default=PLATE, help="the plate JPEG")
    parser.add_argument("--overlay", type=Path, help="also write a check overlay PNG here")
    args = parser.parse_args()
    image = load_image(args.plate)
    gray = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    cells = find_cells(gray)
    if len(cells) != 12:
        raise SystemExit(f"expected 12 photographs on the plate, found {len(cells)}")
    project = new_project([args.plate], axes=["side"], templates="horse")
    view = next(iter(project.views))
    snapshots = []
    for number, (x, y, w, h) in enumerate(cells, start=1):
        mask = cut_horse(gray[y : y + h, x : x + w])
        rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
        top, left = int(rows[0]), int(cols[0])
        crop = mask[top : rows[-1] + 1, left : cols[-1] + 1]
        bbox = (x + left, y + top, crop.shape[1], crop.shape[0])
        snapshots.append(Snapshot(id=f"f{number:02d}", view=view, mask=crop, bbox=bbox))
    project.snapshots = {s.id: s for s in snapshots}
    project.constraints[view] = OrderingConstraints(pinned=("f07",))
    project.distances[view] = compute_distances(project, view)
    project.cycles[view] = compute_cycle(project, view)
    save_project(project, HERE)
    cycle = project.cycles[view]
    print(f"saved {HERE}: {cycle.kind} cycle {' '.join(cycle.order)}")
    if args.overlay:
        atomic_save_png(args.overlay, overlay(image, snapshots))
        print(f"overlay: {args.overlay}")


if __name__ == "__main__":
    main()

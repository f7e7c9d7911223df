"""Rebuild this example project from COCO image 520 and its bird polygons.

    python examples/bird-flock/make_example.py [--coco DIR]

COCO 2017 train image 000000000520 (CC BY-SA 2.0, see ATTRIBUTION.md) shows eight
gulls in flight over a pier at dusk, their wings at different phases of the beat. Each
bird's mask is its COCO instance polygon, filled at the photo's resolution (sub-pixel
vertices, ``cv2.fillPoly`` with a fractional shift). The snapshots ``bird1`` ..
``bird8`` are numbered left to right across the photo. The motion is a wing beat, whose
down-swing mirrors its up-swing: a half cycle (``cycle="auto"`` finds it, and the
project fixes it). The distances and the cycle are computed and saved with the project.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

from herdstudio.core.order.ordering import compute_cycle, compute_distances
from herdstudio.core.project.disk.io import new_project, save_project
from herdstudio.core.project.model import Snapshot

HERE = Path(__file__).resolve().parent
COCO = HERE.parents[2] / "shared" / "data" / "coco-herds"
IMAGE_ID, BIRD = 520, 16
SHIFT = 4
"""Fractional bits of the polygon vertices given to ``cv2.fillPoly``."""


def polygon_mask(polygons: list[list[float]]) -> tuple[np.ndarray, tuple[int, int, int, int]]:
    """A COCO instance's polygons filled into a mask cropped to their box, and that box."""
    points = [np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in polygons]
    every = np.vstack(points)
    x0, y0 = np.floor(every.min(axis=0)).astype(int)
    x1, y1 = np.ceil(every.max(axis=0)).astype(int)
    canvas = np.zeros((y1 - y0 + 1, x1 - x0 + 1), dtype=np.uint8)
    scaled = [np.round((p - [x0, y0]) * (1 << SHIFT)).astype(np.int32) for p in points]
    cv2.fillPoly(canvas, scaled, 1, lineType=cv2.LINE_8, shift=SHIFT)
    mask = canvas > 0
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    crop = mask[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]
    return crop, (int(x0 + cols[0]), int(y0 + rows[0]), crop.shape[1], crop.shape[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--coco", type=Path, default=COCO, help="the coco-herds data folder")
    args = parser.parse_args()
    document = json.loads((args.coco / "coco-instances" / "instances_train2017.json").read_text())
    birds = [
        a
        for a in document["annotations"]
        if a["image_id"] == IMAGE_ID and a["category_id"] == BIRD and not a["iscrowd"]
    ]
    birds.sort(key=lambda a: a["bbox"][0])
    photo = args.coco / "images" / "train2017" / f"{IMAGE_ID:012d}.jpg"
    project = new_project([photo], axes=["side"], templates="goose")
    view = next(iter(project.views))
    for number, bird in enumerate(birds, start=1):
        mask, bbox = polygon_mask(bird["segmentation"])
        name = f"COCO annotation {bird['id']}"
        snap = Snapshot(id=f"bird{number}", view=view, mask=mask, bbox=bbox, name=name)
        project.snapshots[snap.id] = snap
    # Gulls of 20-37 px seen from below: their head/tail cues are too weak for the automatic
    # heading (it keeps the wing-beat order but calls the flock "left", at low confidence,
    # where the gulls whose heads can be seen fly right), so it is off.
    project.parameters = replace(
        project.parameters, cycle="half", shape_cost="euclidean", auto_heading=False
    )
    project.distances[view] = compute_distances(project, view)
    project.cycles[view] = compute_cycle(project, view)
    save_project(project, HERE)
    cycle = project.cycles[view]
    outliers = ", ".join(cycle.outliers) or "none"
    print(f"saved {HERE}: {cycle.kind} cycle {' '.join(cycle.order)}; outliers: {outliers}")


if __name__ == "__main__":
    main()

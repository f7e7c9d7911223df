"""Where the herd-aware cut goes wrong on the COCO herd photos, and what colour alone allows.

Usage (from the repository root; the real data lives in ../shared/data)::

    nice python benchmarks/bench_herd_cut_errors.py [--photos ID ...]

Same protocol as ``bench_herd_cut.py --section cut`` (rectangle only, left to right, each
cut accepted as it comes). Per photo, the mean share of each animal's union (cut | truth):

- ``right``: the IoU itself;
- ``other animal``: cut pixels that belong to another animal of the photo;
- ``background``: cut pixels that belong to no animal;
- ``under accepted``: missed pixels an earlier accepted cut had taken (sure background
  for this cut, by design);
- ``missed``: the other missed pixels.

``colour ceiling``: one graph cut with GrabCut's colour models fitted to the *true* mask
(frozen, ``cv2.GC_EVAL_FREEZE_MODEL``) on the tool's working image (smoothed Lab), from
the rectangle: the best a cut by colour and contrast alone could do with perfect colour
models. Where it is far below 0.80, no better colour model reaches the target.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import bench_herd_cut_data as bench  # noqa: E402

from herdstudio.core.cut import herd  # noqa: E402
from herdstudio.core.cut import initial as cut_init  # noqa: E402

MARGIN = 12
PARTS = ("right", "other animal", "background", "under accepted", "missed")


def decompose(image, animals) -> np.ndarray:
    """Mean share of each error kind over a photo's animals (columns as ``PARTS``)."""
    everyone = np.zeros(image.shape[:2], bool)
    for _, truth in animals:
        everyone |= truth
    taken = np.zeros_like(everyone)
    members: list[herd.Member] = []
    rows = []
    for rect, truth in animals:
        result = herd.herd_cut(image, rect, members=members)
        cut = result.full_mask()
        union = max(1, (cut | truth).sum())
        rows.append(
            np.array(
                [
                    (cut & truth).sum(),
                    (cut & ~truth & everyone).sum(),
                    (cut & ~everyone).sum(),
                    (~cut & truth & taken).sum(),
                    (~cut & truth & ~taken).sum(),
                ]
            )
            / union
        )
        if not result.is_empty:
            members.append(herd.Member(result.mask, result.bbox))
            taken |= cut
    return np.mean(rows, axis=0)


def color_ceiling(image, rect, truth) -> float:
    """IoU of one cut from the rectangle with colour models fitted to the true mask."""
    x, y, w, h = rect
    height, width = image.shape[:2]
    x0, y0 = max(0, x - MARGIN), max(0, y - MARGIN)
    x1, y1 = min(width, x + w + MARGIN), min(height, y + h + MARGIN)
    crop = np.ascontiguousarray(image[y0:y1, x0:x1, :3])
    pixels = cut_init.working_image(crop, (x1 - x0, y1 - y0))
    inside = np.zeros(crop.shape[:2], bool)
    inside[y - y0 : y - y0 + h, x - x0 : x - x0 + w] = True
    true = truth[y0:y1, x0:x1]
    fitted = np.full(crop.shape[:2], cv2.GC_BGD, np.uint8)
    fitted[inside & true] = cv2.GC_PR_FGD
    fitted[inside & ~true] = cv2.GC_PR_BGD
    models = (np.zeros((1, 65)), np.zeros((1, 65)))
    cv2.setRNGSeed(0)
    cv2.grabCut(pixels, fitted, None, *models, 0, cv2.GC_INIT_WITH_MASK)
    labels = np.full(crop.shape[:2], cv2.GC_BGD, np.uint8)
    labels[inside] = cv2.GC_PR_FGD
    cv2.grabCut(pixels, labels, None, *models, 1, cv2.GC_EVAL_FREEZE_MODEL)
    cut = np.zeros_like(truth)
    cut[y0:y1, x0:x1] = (labels & 1).astype(bool)
    return bench.iou(cut, truth)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--photos", nargs="+", type=int, default=[*bench.TRAIN, *bench.VAL])
    args = parser.parse_args()
    if not bench.COCO.is_dir():
        print(f"data not found: {bench.COCO}", file=sys.stderr)
        return 2
    print("## Herd-aware cut, rectangle only: where the error is (share of each union)\n")
    print("| photo | animals | " + " | ".join(PARTS) + " | colour ceiling |")
    print("|---|---|" + "---|" * (len(PARTS) + 1))
    totals, ceilings = [], []
    for image_id in args.photos:
        image, animals = bench.load_photo(image_id)
        animals = [a for a in animals if a[1] is not None]
        if not animals:
            continue
        parts = decompose(image, animals)
        ceiling = [color_ceiling(image, rect, truth) for rect, truth in animals]
        totals += [parts] * len(animals)
        ceilings += ceiling
        cells = " | ".join(f"{v:.3f}" for v in parts)
        print(f"| {image_id} | {len(animals)} | {cells} | {np.mean(ceiling):.3f} |", flush=True)
    cells = " | ".join(f"{v:.3f}" for v in np.mean(totals, axis=0))
    print(f"| **all** | {len(ceilings)} | {cells} | {np.mean(ceilings):.3f} |\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

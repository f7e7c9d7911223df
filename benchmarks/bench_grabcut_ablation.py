"""The ``ablation`` section of bench_grabcut.py: the method with one part switched off.

Run it as ``python benchmarks/bench_grabcut.py --section ablation``; each variant patches
a constant or a function of ``core/cut`` for the duration of its row.
"""

from __future__ import annotations

import statistics
from collections.abc import Iterator
from contextlib import contextmanager

import cv2
import numpy as np
from bench_grabcut import Sample, score, timed

from herdstudio.core.cut import edges as cut_edges
from herdstudio.core.cut import grabcut_steps, segmentation
from herdstudio.core.cut import initial as cut_init
from herdstudio.core.cut.segmentation import grabcut


def _without_lab(crop: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    lab = ORIGINAL_WORKING_IMAGE(crop, size)
    return cv2.cvtColor(lab, cv2.COLOR_LAB2RGB)


def _bilinear_only(image, fg, crop, scale_xy, region) -> np.ndarray:
    x0, y0, x1, y1 = region
    sx, sy = scale_xy
    warp = np.array(
        [
            [sx, 0, (x0 - crop[0]) * sx + 0.5 * sx - 0.5],
            [0, sy, (y0 - crop[1]) * sy + 0.5 * sy - 0.5],
        ]
    )
    soft = cv2.warpAffine(
        fg.astype(np.float32),
        warp,
        (x1 - x0, y1 - y0),
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_REPLICATE,
    )
    return soft > 0.5


ORIGINAL_WORKING_IMAGE = cut_init.working_image
ABLATIONS: dict[str, list[tuple[object, str, object]]] = {
    "full method": [],
    "no background-like start": [(cut_init, "MAX_BACKGROUND_SHARE", 0.0)],
    "band 1 px instead of 5%": [(cut_init, "BAND_FRACTION", 1e-9)],
    "no bilateral smoothing": [(cut_init, "BILATERAL", (1, 0.0, 0.0))],
    "RGB instead of Lab": [(cut_init, "working_image", _without_lab)],
    "no clean-up": [
        (segmentation, "clean_mask", lambda mask, **_: mask.copy()),
        (grabcut_steps, "clean_mask", lambda mask, **_: mask.copy()),
    ],
    "no core retry": [(segmentation, "COLLAPSE_FRACTION", 0.0)],
    "bilinear edges, no guided filter": [(cut_edges, "full_resolution_mask", _bilinear_only)],
    "max_side 200": [(segmentation, "DEFAULT_MAX_SIDE", 200)],
    "max_side 400": [(segmentation, "DEFAULT_MAX_SIDE", 400)],
    "max_side 600": [(segmentation, "DEFAULT_MAX_SIDE", 600)],
}


@contextmanager
def patched(changes: list[tuple[object, str, object]]) -> Iterator[None]:
    saved = [(owner, name, getattr(owner, name)) for owner, name, _ in changes]
    for owner, name, value in changes:
        setattr(owner, name, value)
    try:
        yield
    finally:
        for owner, name, value in saved:
            setattr(owner, name, value)


def ablation(sets: dict[str, list[Sample]]) -> None:
    print("## Ablation (seed 0; mean IoU)\n")
    print("| variant | " + " | ".join(sets) + " | median s |")
    print("|---|" + "---|" * (len(sets) + 1))
    for variant, changes in ABLATIONS.items():
        cells, times = [], {}
        with patched(changes):
            for samples in sets.values():
                values = []
                for sample in samples:
                    with timed(times):
                        max_side = segmentation.DEFAULT_MAX_SIDE
                        pred = grabcut(sample[1], sample[4], max_side=max_side).full_mask()
                    values.append(score(pred, sample)[0])
                cells.append(f"{np.mean(values):.3f}")
        print(
            f"| {variant} | " + " | ".join(cells) + f" | {statistics.median(times['wall']):.3f} |",
            flush=True,
        )
    print()

"""The herd statistics read off one sort equal the straightforward leave-one-out versions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from herdstudio.core.order import left_out, view_pose
from herdstudio.core.order.left_out import medians_without_each, partial_reasons


def _naive_partial_reasons(masks, edge_cut=None):
    """``partial_reasons`` as it was: every snapshot against the herd without it (N^2)."""
    n = len(masks)
    if n < 3:
        return [""] * n
    areas = np.array([max(int(np.count_nonzero(m)), 1) for m in masks], float)
    aspects = np.array([left_out._aspect(m) for m in masks])
    cut = list(edge_cut) if edge_cut is not None else [False] * n
    out = []
    for i in range(n):
        others = np.delete(np.arange(n), i)
        area = areas[i] / float(np.median(areas[others]))
        aspect = aspects[i] / float(np.median(aspects[others]))
        nearest = float(np.min(np.abs(np.log(aspects[others] / aspects[i]))))
        off = abs(math.log(aspect)) > math.log(left_out.ASPECT_FACTOR)
        alone = nearest > math.log(left_out.NEAREST_ASPECT)
        if area < left_out.FRAGMENT_AREA and abs(math.log(aspect)) > math.log(
            left_out.FRAGMENT_ASPECT
        ):
            out.append(
                f"partial: area {area:.0%} of the herd's median and a {aspect:.2f}x "
                "aspect ratio (a fragment)"
            )
        elif area < left_out.PARTIAL_AREA and off and alone:
            out.append(
                f"partial: area {area:.0%} of the herd's median and a "
                f"{aspect:.2f}x aspect ratio (part of the body hidden?)"
            )
        elif cut[i] and off:
            out.append(f"partial: cut by the photo's edge ({aspect:.2f}x the herd's aspect ratio)")
        else:
            out.append("")
    return out


def _random_masks(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    """Rectangles of random sizes (some repeated, so ties occur) with a few holes."""
    masks = []
    for _ in range(n):
        h, w = int(rng.integers(3, 40)), int(rng.integers(3, 90))
        mask = np.zeros((h + 4, w + 4), bool)
        mask[2 : h + 2, 2 : w + 2] = True
        mask &= rng.random(mask.shape) > 0.2 * rng.random()
        masks.append(mask)
    return masks + masks[: n // 5]


@pytest.mark.parametrize("seed", range(12))
def test_medians_without_each_equals_np_median(seed: int) -> None:
    rng = np.random.default_rng(seed)
    values = rng.integers(0, 6, size=int(rng.integers(2, 40))).astype(float)
    if seed % 2:
        values = rng.normal(size=values.size)
    expected = [np.median(np.delete(values, i)) for i in range(values.size)]
    assert medians_without_each(values).tolist() == expected


@pytest.mark.parametrize("seed", range(8))
def test_partial_reasons_equal_the_quadratic_version(seed: int) -> None:
    rng = np.random.default_rng(seed)
    masks = _random_masks(rng, int(rng.integers(3, 60)))
    cut = list(rng.random(len(masks)) < 0.3)
    assert partial_reasons(masks, edge_cut=cut) == _naive_partial_reasons(masks, cut)


def test_nearest_log_ratio_with_ties_and_extremes() -> None:
    values = np.array([2.0, 0.5, 2.0, 8.0, 1.0])
    expected = [
        min(abs(math.log(values[j] / values[i])) for j in range(5) if j != i) for i in range(5)
    ]
    assert left_out._nearest_log_ratios(values).tolist() == expected


@pytest.mark.parametrize("seed", range(6))
def test_breaking_calves_equal_the_quadratic_version(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 30))
    matrix = rng.random((n, n)) ** 3
    matrix = (matrix + matrix.T) / 2
    np.fill_diagonal(matrix, 0)
    ids = [f"s{i}" for i in range(n)]
    nearest = (matrix + np.diag(np.full(n, np.inf))).min(axis=1)
    expected = {}
    for i, sid in enumerate(ids):
        herd = float(np.median(np.delete(nearest, i)))
        ratio = nearest[i] / herd if herd > 0 else math.inf
        if ratio > view_pose.CALF_BREAK:
            expected[sid] = float(ratio)
    assert view_pose.breaking_calves(matrix, ids, ids) == expected

"""Why a snapshot is not in its view's cycle, and which cut-outs are only part of an animal.

A *partial* cut-out (an animal hidden behind another, one cut by the photo's edge, a
fragment) spoils a cycle: it is unlike every full animal, so the optimizer tends to
make it an extreme. It is recognised against the herd, not by absolute size (a calf is
small but whole): its area and its shape (bounding-box aspect, how much of its box it
fills) are compared with the median of the view's other snapshots:

- area under ``PARTIAL_AREA`` of the median *and* an aspect ratio off by more than
  ``ASPECT_FACTOR`` (half a body is about half as wide for its height), with no other
  snapshot within ``NEAREST_ASPECT`` of its aspect (a smooth series of shapes, one
  breathing or stretching, is not partial at its end);
- cut by the photo's edge (the mask touches it) with an aspect off by ``ASPECT_FACTOR``;
- area under ``FRAGMENT_AREA`` of the median with an aspect off by ``FRAGMENT_ASPECT``.

Area alone is never enough: a far or young animal is small but whole.

Partial snapshots are left out of the ordering by default (``Parameters.leave_out_partial``)
unless the user pins them or forces them as an extreme (so are views and poses that do not
belong, ``view_pose``). ``not_in_cycle_reasons``
(``ordering.left_out_reasons``) gives a sentence for every snapshot of a view that is
not in its cycle.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence

import numpy as np

from herdstudio.core.project.model import Project, Snapshot

FRAGMENT_AREA = 0.2
FRAGMENT_ASPECT = 1.25
PARTIAL_AREA = 0.6
ASPECT_FACTOR = 1.5
NEAREST_ASPECT = 1.7


def partial_reasons(
    masks: Sequence[np.ndarray],
    *,
    edge_cut: Sequence[bool] | None = None,
) -> list[str]:
    """For each mask, why it looks like only part of an animal ("" when it looks whole).

    Needs at least three masks to know what the herd looks like (fewer: nothing is called
    partial).

    Parameters
    ----------
    masks : sequence of (h, w) bool ndarray
        The view's cut-outs.
    edge_cut : sequence of bool, optional
        Whether mask i touches the photo's border.

    Returns
    -------
    list of str
        One reason (``"partial: ..."``) or "" per mask.
    """
    n = len(masks)
    if n < 3:
        return [""] * n
    areas = np.array([max(int(np.count_nonzero(m)), 1) for m in masks], float)
    aspects = np.array([_aspect(m) for m in masks])
    cut = list(edge_cut) if edge_cut is not None else [False] * n
    herd_areas, herd_aspects = medians_without_each(areas), medians_without_each(aspects)
    nearests = _nearest_log_ratios(aspects)
    out = []
    for i in range(n):
        area = areas[i] / float(herd_areas[i])
        aspect = aspects[i] / float(herd_aspects[i])
        nearest = float(nearests[i])
        off = abs(math.log(aspect)) > math.log(ASPECT_FACTOR)
        alone = nearest > math.log(NEAREST_ASPECT)
        if area < FRAGMENT_AREA and abs(math.log(aspect)) > math.log(FRAGMENT_ASPECT):
            out.append(
                f"partial: area {area:.0%} of the herd's median and a {aspect:.2f}x "
                "aspect ratio (a fragment)"
            )
        elif area < PARTIAL_AREA and off and alone:
            out.append(
                f"partial: area {area:.0%} of the herd's median and a "
                f"{aspect:.2f}x aspect ratio (part of the body hidden?)"
            )
        elif cut[i] and off:
            out.append(f"partial: cut by the photo's edge ({aspect:.2f}x the herd's aspect ratio)")
        else:
            out.append("")
    return out


def medians_without_each(values: np.ndarray) -> np.ndarray:
    """``out[i]`` = the median of ``values`` without ``values[i]``: one sort, not n.

    Parameters
    ----------
    values : (n,) float ndarray
        n >= 2.

    Returns
    -------
    (n,) float ndarray

    Examples
    --------
    >>> medians_without_each(np.array([1.0, 2.0, 10.0])).tolist()
    [6.0, 5.5, 1.5]
    """
    order = np.argsort(values, kind="stable")
    ranks = np.empty(len(values), int)
    ranks[order] = np.arange(len(values))
    ordered = values[order]
    m = len(values) - 1  # values left

    def at(position: int) -> np.ndarray:  # the position-th of the others, per element
        return np.where(position < ranks, ordered[position], ordered[min(position + 1, m)])

    return at(m // 2) if m % 2 else (at(m // 2 - 1) + at(m // 2)) / 2


def _nearest_log_ratios(values: np.ndarray) -> np.ndarray:
    """``out[i]`` = min over j != i of ``|log(values[j] / values[i])|`` (positive values).

    The nearest ratio is that of a neighbour in sorted order, so one sort gives all (linear
    in the herd after it, where comparing every pair was quadratic).
    """
    order = np.argsort(values, kind="stable")
    ordered = values[order]
    below = np.concatenate([[np.nan], ordered[:-1]])
    above = np.concatenate([ordered[1:], [np.nan]])
    with np.errstate(invalid="ignore"):
        gaps = np.fmin(np.abs(np.log(below / ordered)), np.abs(np.log(above / ordered)))
    out = np.empty_like(gaps)
    out[order] = gaps
    return out


def _aspect(mask: np.ndarray) -> float:
    """Width over height of the mask's True pixels (1 for an empty mask)."""
    mask = np.asarray(mask, bool)
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        return 1.0
    return (cols[-1] - cols[0] + 1) / (rows[-1] - rows[0] + 1)


def touches_edge(snapshot: Snapshot, photo_size: tuple[int, int] | None) -> bool:
    """Whether the snapshot's mask reaches the border of its photo.

    Parameters
    ----------
    snapshot : Snapshot
    photo_size : (int, int) or None
        The photo's (width, height); None checks the left and top borders only.

    Returns
    -------
    bool
    """
    x, y, w, h = snapshot.bbox
    mask = snapshot.mask
    if x <= 0 and mask[:, 0].any() or y <= 0 and mask[0].any():
        return True
    if photo_size is None:
        return False
    width, height = photo_size
    return bool(x + w >= width and mask[:, -1].any() or y + h >= height and mask[-1].any())


def photo_size(project: Project, view_id: str) -> tuple[int, int] | None:
    """The (width, height) of a view's photo read from its header.

    Remembered per path and modification time, so a redraw that asks again does not
    open the file (``stat`` only).

    Parameters
    ----------
    project : Project
    view_id : str

    Returns
    -------
    (int, int) or None
        None if the photo cannot be read.
    """
    path = str(project.image_path(view_id))
    try:
        key = (path, os.stat(path).st_mtime_ns)
    except (OSError, ValueError):
        return None
    if key not in _SIZES:
        if len(_SIZES) >= _SIZES_KEPT:
            _SIZES.clear()
        _SIZES[key] = _header_size(path)
    return _SIZES[key]


_SIZES: dict[tuple[str, int], tuple[int, int] | None] = {}
_SIZES_KEPT = 64


def _header_size(path: str) -> tuple[int, int] | None:
    try:
        from PIL import Image

        with Image.open(path) as image:
            return image.size
    except (OSError, ValueError):
        return None


def view_partials(project: Project, view_id: str) -> dict[str, str]:
    """The view's partial snapshots (not excluded by hand) and why, by snapshot id.

    Parameters
    ----------
    project : Project
    view_id : str

    Returns
    -------
    dict of str to str
    """
    snapshots = project.snapshots_of(view_id, include_excluded=False)
    size = photo_size(project, view_id)
    reasons = partial_reasons(
        [s.mask for s in snapshots], edge_cut=[touches_edge(s, size) for s in snapshots]
    )
    return {s.id: r for s, r in zip(snapshots, reasons, strict=True) if r}


def not_in_cycle_reasons(
    project: Project,
    view_id: str,
    *,
    partials: Mapping[str, str],
    calves: Mapping[str, str] | None = None,
) -> dict[str, str]:
    """A readable reason for every snapshot of the view that is not in its cycle.

    Reasons: ``"excluded by hand"``; ``"partial: ..."``; ``"outlier: ..."`` (its nearest
    shape distance against the threshold mu + c sigma); ``"not chosen by the optimizer"`` (a
    cycle shorter than the snapshots left). Without a cycle yet, only the exclusions and
    those left out before ordering are known.

    Parameters
    ----------
    project : Project
    view_id : str
    partials : mapping of str to str
        Those the ordering left out before it started, with their reasons
        (``ordering.ordered_left_out``: partial, or a view or pose that does not belong).
    calves : mapping of str to str, optional
        The snapshots flagged as a calf, whose reason an outlier takes.

    Returns
    -------
    dict of str to str
        By snapshot id, in project order.
    """
    cycle = project.cycles.get(view_id)
    in_cycle = set(cycle.order) if cycle is not None else set()
    out: dict[str, str] = {}
    outliers = _outlier_texts(project, view_id)
    for snapshot in project.snapshots_of(view_id):
        sid = snapshot.id
        if sid in in_cycle:
            continue
        if snapshot.excluded:
            out[sid] = "excluded by hand"
        elif sid in partials:
            out[sid] = partials[sid]
        elif cycle is None:
            continue
        elif sid in cycle.outliers and calves and sid in calves:
            out[sid] = f"{calves[sid]}, too unlike the others for the cycle"
        elif sid in cycle.outliers:
            out[sid] = outliers.get(sid, "outlier: unlike every other snapshot")
        else:
            out[sid] = "not chosen by the optimizer"
    return out


def _outlier_texts(project: Project, view_id: str) -> dict[str, str]:
    """``outlier: nearest distance d > threshold t`` for the cycle's outliers."""
    cycle, distances = project.cycles.get(view_id), project.distances.get(view_id)
    if cycle is None or distances is None or not cycle.outliers:
        return {}
    ids = list(distances.snapshot_ids)
    index = {sid: i for i, sid in enumerate(ids)}
    matrix = np.asarray(distances.matrix, float) + np.diag(np.full(len(ids), np.inf))
    nearest = matrix.min(axis=1)
    c = project.parameters.outlier_c
    threshold = nearest.mean() + c * nearest.std()
    return {
        sid: (
            f"outlier: nearest shape distance {nearest[index[sid]]:.3f} > threshold "
            f"{threshold:.3f} (mean + {c:g} sd)"
        )
        for sid in cycle.outliers
        if sid in index
    }

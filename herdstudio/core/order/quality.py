"""How good a cycle is, in words and the numbers behind them, against the herd's own spread.

A step of the cycle (the shape distance between two neighbouring frames, the closing step
of a full cycle included; a half cycle plays back and forth over the same steps) is
measured against the median distance of all pairs of the view's snapshots, so the verdict
does not depend on the species or the shape method. On the gallop example (a real
sequence) the mean step is 0.73 of that median and the worst 0.91; a random order comes
near 1 and its worst step well above.

- ``"too few frames for a loop"``: under ``MIN_FRAMES`` distinct frames;
- ``"jerky"``: the worst step over ``JERKY_WORST`` (a jump bigger than between most pairs);
- ``"no clear motion"``: the mean step over ``UNCLEAR_MEAN``: neighbours about as unlike
  as any two snapshots, so the herd holds different animals or poses more than the
  phases of one motion;
- ``"smooth"``: the mean step at most ``SMOOTH_MEAN`` and the worst at most ``SMOOTH_WORST``;
- ``"uneven"`` otherwise: mostly smooth with some jumps.

An ideal loop of N evenly spaced phases has a mean step of about 0.56 of the median pair
distance at N = 7 and 0.37 at N = 12; shape noise adds to it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from herdstudio.core.project.model import Cycle, Distances, Project

MIN_FRAMES = 4
SMOOTH_MEAN = 0.8
SMOOTH_WORST = 1.0
UNCLEAR_MEAN = 0.9
JERKY_WORST = 1.25


@dataclass(frozen=True, slots=True)
class Quality:
    """A cycle's verdict and its numbers: steps as shares of the median pair distance.

    Attributes
    ----------
    verdict : str
        "smooth", "uneven", "jerky", "no clear motion" or "too few frames for a loop".
    frames : int
        Frames in the cycle.
    played_frames : int
        Frames shown per loop (a half cycle plays back and forth).
    mean_step, worst_step : float
        The mean and largest step between neighbours, over ``median_pair``.
    median_pair : float
        The median shape distance of all pairs of the view's snapshots.
    """

    verdict: str
    frames: int
    played_frames: int
    mean_step: float
    worst_step: float
    median_pair: float

    @property
    def text(self) -> str:
        """One line: the verdict, then the numbers behind it."""
        return (
            f"{self.verdict}: {self.frames} frames ({self.played_frames} played per loop), "
            f"mean step {self.mean_step:.2f} and worst {self.worst_step:.2f} of the herd's "
            f"median shape distance ({self.median_pair:.3f})"
        )

    def as_json(self) -> dict:
        """The verdict and numbers as a JSON-ready dict (``order --json`` ``"quality"``)."""
        return {
            "verdict": self.verdict,
            "frames": self.frames,
            "played_frames": self.played_frames,
            "mean_step": round(self.mean_step, 4),
            "worst_step": round(self.worst_step, 4),
            "median_pair": round(self.median_pair, 4),
            "text": self.text,
        }


def cycle_quality(
    order: Sequence[str], distances: Distances, *, kind: str = "full"
) -> Quality | None:
    """The verdict of a cycle played in ``order``.

    Parameters
    ----------
    order : sequence of str
        Snapshot ids of ``distances``.
    distances : Distances
        The view's shape distances.
    kind : {"full", "half"}
        A full cycle's last frame steps back to its first.

    Returns
    -------
    Quality or None
        None when an id of ``order`` is not in ``distances`` (stale distances), the view has
        fewer than 3 snapshots, or the order fewer than 2.
    """
    ids = {sid: i for i, sid in enumerate(distances.snapshot_ids)}
    if any(sid not in ids for sid in order) or len(ids) < 3 or len(order) < 2:
        return None
    matrix = np.asarray(distances.matrix, float)
    median = float(np.median(matrix[np.triu_indices(len(ids), 1)]))
    nodes = [ids[sid] for sid in order]
    pairs = list(zip(nodes, nodes[1:], strict=False))
    if kind == "full":
        pairs.append((nodes[-1], nodes[0]))
    steps = np.array([matrix[a, b] for a, b in pairs]) / (median if median > 0 else 1.0)
    played = len(nodes) if kind == "full" else max(2 * len(nodes) - 2, len(nodes))
    mean, worst = float(steps.mean()), float(steps.max())
    return Quality(_verdict(len(nodes), mean, worst), len(nodes), played, mean, worst, median)


def _verdict(frames: int, mean: float, worst: float) -> str:
    if frames < MIN_FRAMES:
        return "too few frames for a loop"
    if worst > JERKY_WORST:
        return "jerky"
    if mean > UNCLEAR_MEAN:
        return "no clear motion"
    if mean <= SMOOTH_MEAN and worst <= SMOOTH_WORST:
        return "smooth"
    return "uneven"


def stored_quality(cycle: Cycle | None, distances: Distances | None) -> Quality | None:
    """The verdict of a stored cycle over its view's stored distances.

    Parameters
    ----------
    cycle : Cycle or None
    distances : Distances or None

    Returns
    -------
    Quality or None
        None if either is missing or they do not match.
    """
    if cycle is None or distances is None:
        return None
    return cycle_quality(cycle.order, distances, kind=cycle.kind)


def quality_notes(project: Project, views: Sequence[str]) -> tuple[str, ...]:
    """``cycle of view 'side': smooth: ...`` for each view with a stored cycle to judge.

    Parameters
    ----------
    project : Project
    views : sequence of str

    Returns
    -------
    tuple of str
    """
    notes = []
    for view in views:
        quality = stored_quality(project.cycles.get(view), project.distances.get(view))
        if quality is not None:
            notes.append(f"cycle of view {view!r}: {quality.text}")
    return tuple(notes)

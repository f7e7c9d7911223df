"""A view's period as a cumulative timeline of its played steps, each as long as its frame's hold.

Without holds every step is one frame step long and the timeline is ``0, 1, ..., p``. A
frame held ``h`` steps stands still for ``h - min(h, 1)`` steps and blends toward the next
frame in the rest, so a held frame's motion keeps the speed of the others.

>>> starts = step_starts([1.0, 2.0, 1.0])
>>> starts
(0.0, 1.0, 3.0, 4.0)
>>> step_at(starts, 1.5), step_at(starts, 2.5)
((1, 0.0), (1, 0.5))
>>> step_durations_ms(starts, 400.0)
[100, 200, 100]
"""

from __future__ import annotations

import bisect
import itertools
from collections.abc import Iterable, Sequence


def step_starts(holds: Iterable[float]) -> tuple[float, ...]:
    """Where each played step starts, in frame steps, with the period's length last.

    Parameters
    ----------
    holds : iterable of float
        Each played step's hold (its frame's), in played order.

    Returns
    -------
    tuple of float
        ``p + 1`` non-decreasing values from 0: the steps' starts, then their sum.
    """
    return tuple(itertools.accumulate(holds, initial=0.0))


def step_at(starts: Sequence[float], u: float) -> tuple[int, float]:
    """The step shown ``u`` frame steps into the period, and its blend toward the next step.

    Parameters
    ----------
    starts : sequence of float
        Step starts (``step_starts``).
    u : float
        Frame steps from the period's start, in [0, ``starts[-1]``].

    Returns
    -------
    step : int
        The played step, in [0, p); the period's very end is step 0 again.
    blend : float
        In [0, 1]: 0 while the frame stands still, rising over its last step (or over
        all of it when it is held less than a step).
    """
    step = bisect.bisect_right(starts, u + 1e-9) - 1
    if step >= len(starts) - 1:
        return 0, 0.0
    hold = starts[step + 1] - starts[step]
    moving = min(hold, 1.0)
    return step, min(max((u - starts[step] - (hold - moving)) / moving, 0.0), 1.0)


def step_durations_ms(starts: Sequence[float], period_ms: float) -> list[int]:
    """Whole-millisecond durations of the steps when the timeline lasts ``period_ms``.

    Rounding is cumulative: the durations add up to the rounded period, so views of
    different lengths never drift apart.

    Parameters
    ----------
    starts : sequence of float
        Step starts (``step_starts``).
    period_ms : float
        The period's length in milliseconds.

    Returns
    -------
    list of int
        One duration per step.
    """
    edges = [round(period_ms * start / starts[-1]) for start in starts]
    return [b - a for a, b in itertools.pairwise(edges)]

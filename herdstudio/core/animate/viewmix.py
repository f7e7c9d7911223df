"""The 2.5D view: for a viewing angle between two views' axes, how much of each view to show.

The nearer view is shown alone except within ``crossfade`` degrees around the midway
angle, where the two cross-fade with a smoothstep. ``Playback.view_mix`` asks this module;
the exported player runs the same ``mix_weight`` in JavaScript.

>>> round(mix_weight(45.0, 90.0, 30.0), 3), mix_weight(10.0, 90.0, 30.0)
(0.5, 0.0)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from herdstudio.core.pose.view_axes import view_axis_vector
from herdstudio.core.project.model import ViewAxis


@dataclass(frozen=True, slots=True)
class ViewMix:
    """Cross-fade weights of the views for one viewing angle; ``primary`` weighs most.

    Parameters
    ----------
    angle : float
        The viewing angle in degrees from the first view's axis, clamped to the span.
    weights : mapping of str to float
        View id to weight; the weights add up to 1.
    primary : str
        The view with the larger weight.
    """

    angle: float
    weights: Mapping[str, float]
    primary: str


def mix_weight(angle: float, span: float, crossfade: float) -> float:
    """Weight of the second view: 0 near the first axis, 1 near the second, smoothstep between.

    Parameters
    ----------
    angle : float
        Degrees from the first view's axis.
    span : float
        Degrees between the two views' axes.
    crossfade : float
        Width in degrees of the cross-fade around ``span / 2`` (0: a hard switch).

    Returns
    -------
    float
        In [0, 1].
    """
    width = min(max(crossfade, 0.0), span)
    mid = span / 2.0
    if width <= 0:
        return 0.0 if angle < mid else 1.0
    x = min(max((angle - (mid - width / 2.0)) / width, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


def axis_vector(axis: ViewAxis) -> np.ndarray:
    """Unit animal-to-camera direction of a named or custom axis (``view_axes``' convention).

    Parameters
    ----------
    axis : str or (3,) tuple of float
        ``"side"``, ``"top"``, ``"front"`` or a direction.

    Returns
    -------
    (3,) float64 ndarray
    """
    return view_axis_vector(axis)


def axis_angle(axes: Sequence[ViewAxis]) -> float:
    """Degrees between the first two axes (0 with fewer than two).

    Parameters
    ----------
    axes : sequence of view axes
        The views' axes, the first two compared.

    Returns
    -------
    float
        In [0, 180].
    """
    if len(axes) < 2:
        return 0.0
    a, b = (axis_vector(axis) for axis in axes[:2])
    return math.degrees(math.acos(float(np.clip(np.dot(a, b), -1.0, 1.0))))


def view_mix(views: Sequence[str], span: float, angle: float, crossfade: float) -> ViewMix:
    """Weights of the first two views at ``angle`` degrees from the first view's axis.

    Parameters
    ----------
    views : sequence of str
        One or two view ids, the first the reference.
    span : float
        Degrees between their axes (``axis_angle``).
    angle : float
        The viewing angle, clamped to [0, span].
    crossfade : float
        As for ``mix_weight``.

    Returns
    -------
    ViewMix
        With one view (or no span), that view at weight 1.
    """
    first = views[0]
    if len(views) < 2 or span <= 0:
        return ViewMix(float(angle), {first: 1.0}, first)
    second = views[1]
    a = min(max(float(angle), 0.0), span)
    w = mix_weight(a, span, crossfade)
    return ViewMix(a, {first: 1.0 - w, second: w}, second if w > 0.5 else first)

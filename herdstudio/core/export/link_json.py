"""The link as ``poses.json`` and ``herdstudio link --json`` write it.

How the two views' cycles pair frame by frame, and how that was found: the method, the
shift and its direction, the confidence and whether the link is ambiguous.
"""

from __future__ import annotations

from herdstudio.core.pose.linking_shared import compared_direction
from herdstudio.core.project.model import Project


def poses_link(project: Project) -> dict | None:
    """The link as written to ``poses.json``: its frame pairs and how it was found.

    Parameters
    ----------
    project : Project

    Returns
    -------
    dict or None
        None without a link. Keys: ``views``, ``method``, ``shift``, ``reversed``,
        ``direction``, ``confidence`` (None for a shift picked by hand), ``ambiguous``,
        ``picked_by_hand``, ``compared_along`` (the model direction the shared method
        compared along, ``linking_shared.compared_direction``; None for Eq. 8), ``cost``
        and ``pairs``.
    """
    link = project.link
    if link is None:
        return None
    along = None
    if link.method == "shared" and all(v in project.views for v in link.views):
        axes = [project.views[v].axis for v in link.views]
        d = compared_direction(axes[0], axes[1])
        along = None if d is None else [round(float(c), 6) for c in d]
    confidence = link.confidence
    return {
        "views": list(link.views),
        "method": link.method,
        "shift": link.shift,
        "reversed": link.reversed,
        "direction": "reversed" if link.reversed else "forward",
        "confidence": None if confidence is None else round(float(confidence), 6),
        "ambiguous": bool(link.ambiguous),
        "picked_by_hand": confidence is None and bool(link.costs_forward),
        "compared_along": along,
        "cost": float(link.costs[link.shift]) if link.shift < len(link.costs) else None,
        "pairs": [list(p) for p in link.pairs],
    }

"""What the graph panel shows besides pixels, worked out once per project state, any thread.

The left-out and flagged reasons (``ordering.left_out_and_flagged``), whether the cycle is
out of date (``pipeline.status``) and the MDS layout cost tens of milliseconds on a big
herd. ``graph_facts`` computes them from a (detached) project in a worker — the recompute
job does it for the project its edit makes, and a hidden panel does it after each edit —
and ``FactsCache`` keeps them against the identities of the frozen values they were made
from, so the GUI thread only looks them up (and computes them itself on a miss only).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from herdstudio.core import pipeline
from herdstudio.core.order.layout import classical_mds
from herdstudio.core.order.ordering import left_out_and_flagged
from herdstudio.core.project.model import Project


@dataclass(frozen=True)
class GraphFacts:
    """One view's reasons, staleness and layout (``positions`` follow ``distances``)."""

    key: tuple[object, ...]
    reasons: dict[str, str]
    flagged: dict[str, str]
    stale: bool
    positions: np.ndarray | None


def facts_key(project: Project, view_id: str) -> tuple[object, ...]:
    """The frozen values the facts of ``view_id`` depend on (compared by identity)."""
    return (
        project.views.get(view_id),
        tuple(project.snapshots_of(view_id)),
        project.constraints.get(view_id),
        project.parameters,
        project.distances.get(view_id),
        project.cycles.get(view_id),
    )


def graph_facts(project: Project, view_id: str, positions: np.ndarray | None = None) -> GraphFacts:
    """Work the facts of one view out (any thread; ``project`` is read only); the layout
    only without ``positions`` (those of the same distances)."""
    reasons, flagged = left_out_and_flagged(project, view_id)
    cycle = project.cycles.get(view_id)
    stale = cycle is not None and (
        pipeline.status(project, ["cycle"], keys=[view_id])[0].state == "stale"
    )
    distances = project.distances.get(view_id)
    if positions is None and distances is not None:
        positions = classical_mds(distances.matrix)
    return GraphFacts(facts_key(project, view_id), reasons, flagged, stale, positions)


def _same(a: tuple[object, ...], b: tuple[object, ...]) -> bool:
    return len(a) == len(b) and all(
        x is y or (isinstance(x, tuple) and isinstance(y, tuple) and _same(x, y))
        for x, y in zip(a, b, strict=True)
    )


class FactsCache:
    """The last facts handed over per view; ``get`` gives them if they still hold."""

    def __init__(self) -> None:
        self._facts: dict[str, GraphFacts] = {}

    def put(self, view_id: str, facts: GraphFacts) -> None:
        """Keep ``facts`` (worked out elsewhere) for ``view_id``."""
        self._facts[view_id] = facts

    def get(self, project: Project, view_id: str) -> GraphFacts:
        """The facts of the project's current state: kept ones, else computed now."""
        kept = self._facts.get(view_id)
        key = facts_key(project, view_id)
        if kept is not None and _same(kept.key, key):
            return kept
        same_layout = kept is not None and key[4] is kept.key[4]
        facts = graph_facts(project, view_id, kept.positions if same_layout else None)
        self._facts[view_id] = facts
        return facts

    def holds(self, project: Project, view_id: str) -> bool:
        """Whether the kept facts of ``view_id`` still hold for ``project``."""
        kept = self._facts.get(view_id)
        return kept is not None and _same(kept.key, facts_key(project, view_id))

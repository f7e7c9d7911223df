"""The steps as one table, and the freshness rule that reads it."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from herdstudio.core.errors import HerdstudioError
from herdstudio.core.order import ordering
from herdstudio.core.pipeline.report import Status, Step
from herdstudio.core.pose import heading, link_step, posing
from herdstudio.core.project.edit import DELETE, Change
from herdstudio.core.project.model import TABLE_FIELDS, Progress, Project


@dataclass(frozen=True, slots=True)
class StepSpec:
    """One saved step: where its result lives, what it depends on, how it is computed.

    Attributes
    ----------
    name : {"heading", "distances", "cycle", "fit", "link"}
        The step.
    field : str
        The ``Project`` field its results live in.
    inputs : callable ``(project, key) -> str``
        The fingerprint a current result carries.
    compute : callable ``(project, key, progress) -> str``
        Stores the new result into ``project`` (a detached copy) and returns a note.
    stale : str
        The line ``stale_results`` prints, with ``{key}``.
    """

    name: Step
    field: str
    inputs: Callable[[Project, str], str]
    compute: Callable[[Project, str, Progress | None], str]
    stale: str

    def stored(self, project: Project, key: str) -> Any:
        """The saved result for ``key`` (None when there is none)."""
        value = getattr(project, self.field)
        return value.get(key) if self.field in TABLE_FIELDS else value


def _compute_heading(project: Project, key: str, progress: Progress | None) -> str:
    estimate = heading.compute_heading(project, key, progress=progress)
    flipped = heading.apply_heading(project, estimate, project.headings.get(key))
    return f"flipped {', '.join(flipped)} to face {estimate.facing}" if flipped else ""


def _compute_into(table: str, compute: Callable[..., Any]) -> Callable[..., str]:
    """A step compute that stores ``compute(project, key, progress=...)`` under ``key``."""

    def run(project: Project, key: str, progress: Progress | None) -> str:
        getattr(project, table)[key] = compute()(project, key, progress=progress)
        return ""

    return run


def _compute_cycle(project: Project, key: str, progress: Progress | None) -> str:
    """The cycle, from the stored distances when they are current (else computed now)."""
    distances = project.distances.get(key) if is_fresh(project, "distances", key) else None
    project.cycles[key] = ordering.compute_cycle(
        project, key, distances=distances, progress=progress
    )
    return ""


def _compute_link(project: Project, _key: str, _progress: Progress | None) -> str:
    project.link = link_step.compute_link(project)
    return ""


# the step functions are looked up when called, so a test can replace them on the module
STEP_TABLE: dict[Step, StepSpec] = {
    spec.name: spec
    for spec in (
        StepSpec(
            "heading",
            "headings",
            lambda p, k: heading.heading_inputs(p, k),
            _compute_heading,
            "the heading of view {key!r} is stale",
        ),
        StepSpec(
            "distances",
            "distances",
            lambda p, k: ordering.distances_inputs(p, k),
            _compute_into("distances", lambda: ordering.compute_distances),
            "the shape distances of view {key!r} are stale",
        ),
        StepSpec(
            "cycle",
            "cycles",
            lambda p, k: ordering.cycle_inputs(p, k),
            _compute_cycle,
            "the cycle of view {key!r} is stale",
        ),
        StepSpec(
            "fit",
            "fits",
            lambda p, k: posing.fit_inputs(p, k),
            _compute_into("fits", lambda: posing.compute_fit),
            "the fit of snapshot {key!r} is stale",
        ),
        StepSpec(
            "link",
            "link",
            lambda p, _k: link_step.link_inputs(p),
            _compute_link,
            "the link of the two views is stale",
        ),
    )
}
STEPS: tuple[Step, ...] = tuple(STEP_TABLE)
"""The steps whose results are saved in the project, in the order they depend on."""
VIEW_STEPS: tuple[Step, ...] = ("heading", "distances", "cycle")
"""The steps keyed by view, run view by view before the fits."""


def views_of(project: Project, views: Iterable[str] | None) -> list[str]:
    """The views a run works on: those with a snapshot that is not excluded.

    Parameters
    ----------
    project : Project
        Read only.
    views : iterable of str or None
        Only these (unknown ids are dropped); None: every view.

    Returns
    -------
    list of str
    """
    chosen = project.views if views is None else [v for v in views if v in project.views]
    return [v for v in chosen if project.snapshots_of(v, include_excluded=False)]


def keys_of(project: Project, step: Step, views: list[str]) -> list[str]:
    """Default keys of a step: the views, or the snapshots of their current cycles.

    Parameters
    ----------
    project : Project
        Read only.
    step : str
        A step of ``STEP_TABLE``.
    views : list of str
        The views of the run.

    Returns
    -------
    list of str
        Empty for ``heading`` while ``auto_heading`` is off.
    """
    if step == "heading" and not project.parameters.auto_heading:
        return []
    if step != "fit":
        return list(views)
    return [sid for v in views if v in project.cycles for sid in project.cycles[v].order]


def result_state(project: Project, step: Step, key: str) -> Status:
    """The freshness rule itself, for one result.

    Parameters
    ----------
    project : Project
        Read only.
    step : str
        A step of ``STEP_TABLE``.
    key : str
        Its key (view or snapshot id).

    Returns
    -------
    Status
        ``missing``, ``stale``, ``hand-kept`` (a fit marked manual) or ``up to date``,
        with a note when the fingerprint could not be made.
    """
    spec = STEP_TABLE[step]
    result = spec.stored(project, key)
    if result is None:
        return Status(step, key, "missing")
    fresh, note = same_inputs(result, lambda: spec.inputs(project, key))
    if step == "fit" and result.manual:
        note = "" if fresh else "hand-corrected fit kept; its inputs changed"
        return Status(step, key, "hand-kept", note)
    return Status(step, key, "up to date" if fresh else "stale", note)


def same_inputs(result: Any, fingerprint: Callable[[], str]) -> tuple[bool, str]:
    """The one comparison of fingerprints: whether ``result.inputs`` is ``fingerprint()``.

    Parameters
    ----------
    result : object with ``inputs``
        A saved result or a sprite set.
    fingerprint : callable ``() -> str``
        Its step's fingerprint of the project now.

    Returns
    -------
    tuple of (bool, str)
        Whether it is current, and why not when the fingerprint cannot be made (e.g. a
        template file is gone: it cannot be current then).
    """
    try:
        return result.inputs == fingerprint(), ""
    except HerdstudioError as error:  # what it was computed from is gone: it cannot be current
        return False, str(error)


def is_fresh(project: Project, step: Step, key: str) -> bool:
    """Whether ``key``'s stored result of ``step`` matches the project now (manual or not).

    Parameters
    ----------
    project : Project
        Read only.
    step : str
        A step of ``STEP_TABLE``.
    key : str
        Its key (view or snapshot id).

    Returns
    -------
    bool
        False when there is none.
    """
    result = STEP_TABLE[step].stored(project, key)
    return (
        result is not None and same_inputs(result, lambda: STEP_TABLE[step].inputs(project, key))[0]
    )


def link_status(project: Project) -> list[Status]:
    """The link's state: missing when two views have a cycle, stale when a view lost it.

    Parameters
    ----------
    project : Project
        Read only.

    Returns
    -------
    list of Status
        Empty when there is no link and fewer or more than two views have a cycle.
    """
    with_cycles = [v for v in project.views if v in project.cycles]
    link = project.link
    if link is None:
        return [Status("link", "+".join(with_cycles), "missing")] if len(with_cycles) == 2 else []
    key = "+".join(link.views)
    if set(link.views) - set(with_cycles):
        return [Status("link", key, "stale", "a linked view has no cycle")]
    return [result_state(project, "link", key)]


def changes_between(before: Project, after: Project) -> list[Change]:
    """The swaps that turn ``before`` into ``after`` (a detached copy the steps ran on).

    Parameters
    ----------
    before, after : Project
        The project and its detached copy; only the snapshots and the results differ.

    Returns
    -------
    list of (field, key, value)
        ``DELETE`` as the value of what ``after`` no longer holds.
    """
    changes: list[Change] = []
    for name in ("snapshots", *(s.field for s in STEP_TABLE.values() if s.field in TABLE_FIELDS)):
        old, new = getattr(before, name), getattr(after, name)
        changes += [(name, k, v) for k, v in new.items() if old.get(k) is not v]
        changes += [(name, k, DELETE) for k in old if k not in new]
    if after.link is not before.link:
        changes.append(("link", "", DELETE if after.link is None else after.link))
    return changes

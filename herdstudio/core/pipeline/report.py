"""What the pipeline says back: a result's state, one step's outcome, a run's report."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, get_args

from herdstudio.core.animate.sprite_set import SpriteSet
from herdstudio.core.project.edit import Edit

Step = Literal["heading", "distances", "cycle", "fit", "link"]
State = Literal["missing", "stale", "hand-kept", "up to date"]
Action = Literal["computed", "reused", "kept", "skipped"]
Log = Callable[[str], None]
STEP_UNITS = 1000
"""Progress units per step (the inner progress of a long step is spread over them)."""

STEP_NAMES: tuple[Step, ...] = get_args(Step)
"""The saved steps, in the order they depend on (``steps.STEP_TABLE`` has one row each)."""


@dataclass(frozen=True, slots=True)
class Status:
    """One saved result's state, as ``pipeline.status`` reports it.

    Attributes
    ----------
    step : {"heading", "distances", "cycle", "fit", "link"}
        The step.
    key : str
        A view, a snapshot id (fits) or the two views joined by ``+`` (the link).
    state : {"missing", "stale", "hand-kept", "up to date"}
        What the freshness rule says.
    note : str
        Why, when there is more to say (a fingerprint that could not be made).
    """

    step: Step
    key: str
    state: State
    note: str = ""

    @property
    def needed(self) -> bool:
        """Whether ``ensure`` computes it (without ``force``)."""
        return self.state in ("missing", "stale")


@dataclass(frozen=True, slots=True)
class StepRecord:
    """One step's outcome in a run.

    Attributes
    ----------
    step : str
        A step of ``STEP_NAMES``, or ``"sprites"``.
    key : str
        Its view or snapshot id.
    action : {"computed", "reused", "kept", "skipped"}
        What the run did with it.
    seconds : float
        Time spent computing it.
    note : str
        A line for the user (a heading's flips, a missing photo).
    """

    step: str
    key: str
    action: Action
    seconds: float = 0.0
    note: str = ""


@dataclass
class PipelineReport:
    """What ``ensure`` did, filled as the steps finish.

    Attributes
    ----------
    records : list of StepRecord
        One per step and key.
    edit : Edit or None
        The new results (and the heading's flips) as one edit; None while nothing changed.
    sprites : dict of str to SpriteSet
        The sprites built, by view.
    saved : pathlib.Path or None
        Where ``commit`` saved the project.
    seconds : float
        The run's time.
    """

    records: list[StepRecord] = field(default_factory=list)
    edit: Edit | None = None
    sprites: dict[str, SpriteSet] = field(default_factory=dict)
    saved: Path | None = None
    seconds: float = 0.0

    def count(self, action: Action, step: str | None = None) -> int:
        """How many records have ``action`` (of ``step`` only, when given)."""
        return sum(1 for r in self.records if r.action == action and step in (None, r.step))

    @property
    def changed(self) -> bool:
        """Whether any saved result was computed (sprites do not count)."""
        return self.edit is not None

    def summary(self) -> list[str]:
        """One line per step kind: how many were computed and reused, and the time."""
        lines = []
        for step in (*STEP_NAMES, "sprites"):
            records = [r for r in self.records if r.step == step]
            if not records:
                continue
            parts = [
                f"{n} {action}"
                for action in ("computed", "reused", "kept", "skipped")
                if (n := sum(1 for r in records if r.action == action))
            ]
            seconds = sum(r.seconds for r in records)
            lines.append(f"{step:<9} {', '.join(parts)} ({seconds:.1f} s)")
        lines += [f"note: {r.step} {r.key}: {r.note}" for r in self.records if r.note]
        return lines

    def headline(self) -> str:
        """The edit's one-line summary for a status line, e.g. ``Computed 2 cycles, 7 fits``."""
        return self.edit.text if self.edit is not None else "Everything was up to date"


def edit_text(report: PipelineReport) -> str:
    """The undo entry's label from the computed records, e.g. ``Compute 2 cycles, 7 fits``.

    Parameters
    ----------
    report : PipelineReport

    Returns
    -------
    str
        "Update the results" when nothing was computed.
    """
    parts = []
    for step in STEP_NAMES:
        n = report.count("computed", step)
        if n and step == "link":
            parts.append("the link")
        elif n:
            plural = "" if n == 1 or step == "distances" else "s"
            parts.append(f"{n} {step}{plural}")
    return "Compute " + ", ".join(parts) if parts else "Update the results"

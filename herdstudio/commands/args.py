"""Range-checked argparse types shared by every command: a bad number is a one-line usage error.

``int_in(1, 100)`` and ``float_in(0.1, 1000)`` give argparse ``type=`` callables that
accept only finite numbers in the closed range, so ``--fps 1e-9``, ``--speed 1e-300``,
``--budget 0`` or ``--seed -1`` are refused by argparse itself, naming the option and the
range, before any file is read.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Iterable
from pathlib import Path

from herdstudio.core.errors import HerdstudioError
from herdstudio.core.project.model import PARAMETER_RANGES, Project
from herdstudio.core.project.outputs import check_output

COORD_MAX = 1_000_000.0
"""Largest pixel coordinate or radius accepted (no photo herdstudio opens is wider)."""


def int_in(low: int, high: int) -> Callable[[str], int]:
    """An argparse type: a whole number in [low, high]."""

    def parse(text: str) -> int:
        try:
            value = int(text.strip(), 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be from {low} to {high}, got {text.strip()}")
        return value

    parse.__name__ = "whole number"
    return parse


def float_in(low: float, high: float) -> Callable[[str], float]:
    """An argparse type: a finite number in [low, high]."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(value) or not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be from {low:g} to {high:g}, got {text!r}")
        return value

    parse.__name__ = "number"
    return parse


SEED = int_in(*PARAMETER_RANGES["seed"])
POINTS = int_in(*PARAMETER_RANGES["points"])
"""Contour points per mask, as the project parameter allows (``model.PARAMETER_RANGES``)."""
FPS = float_in(*PARAMETER_RANGES["fps"])
"""Frames per second, as the project parameter allows."""
SPEED = float_in(0.01, 100.0)


def check_output_file(
    path: Path, option: str, *, inputs: Iterable[Path] = (), project: Project | None = None
) -> None:
    """Refuse an output file over the inputs or the project, a folder, or in a missing folder.

    Checked before any work, so a long computation does not end in a write error
    (``outputs.check_output``: the one output rule).
    """
    check_output(path, project=project, inputs=inputs, option=option, error=HerdstudioError)

"""The project schema knows every method the stages offer (and nothing else)."""

from __future__ import annotations

from herdstudio.core.order import shape_context
from herdstudio.core.order.path import motion as motion_path
from herdstudio.core.pose import fitting
from herdstudio.core.project.model import PARAMETER_RANGES
from herdstudio.core.project.schema import PARAMETER_CHOICES


def test_parameter_choices_match_the_stages():
    # A stage that adds a method must add it to PARAMETER_CHOICES too, or projects using
    # it would be refused when loaded.
    assert PARAMETER_CHOICES == {
        "shape_method": shape_context.METHODS,
        "shape_cost": shape_context.COSTS,
        "optimizer": motion_path.METHODS,
        "fit_method": fitting.METHODS,
        "cycle": motion_path.CYCLES,
    }


def test_the_points_range_is_what_the_distance_code_runs():
    # A project with more points than shape_context allows would load, then fail in `run`.
    assert PARAMETER_RANGES["points"][1] == shape_context.MAX_POINTS

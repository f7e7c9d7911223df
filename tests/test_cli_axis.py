"""``herdstudio new --axis`` and ``fit --view`` take an angle in degrees about the vertical."""

from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

from herdstudio.cli import main
from herdstudio.commands.fitting import parse_view
from herdstudio.core.errors import FitError
from herdstudio.core.pose.view_axes import axis_about_vertical, axis_degrees, view_basis
from herdstudio.core.project.disk.io import load_project


def test_new_takes_angles_about_the_vertical(tmp_path):
    photos = []
    for name in ("a.jpg", "b.jpg"):
        photos.append(tmp_path / name)
        Image.fromarray(np.full((40, 60, 3), 120, np.uint8)).save(photos[-1])
    out = tmp_path / "dog.herd"
    args = ["new", *map(str, photos), "--out", str(out), "--axis", "45", "--axis=-50deg"]
    assert main(args) == 0
    axes = [v.axis for v in load_project(out).views.values()]
    assert axes[0] == pytest.approx((math.sqrt(0.5), 0.0, math.sqrt(0.5)))
    assert axis_degrees(axes[1]) == pytest.approx(-50.0)


@pytest.mark.parametrize(
    ("degrees", "vector"), [(0, (0, 0, 1)), (90, (1, 0, 0)), (-90, (-1, 0, 0)), (180, (0, 0, -1))]
)
def test_angles_name_the_usual_views(degrees, vector):
    assert axis_about_vertical(degrees) == pytest.approx(vector)
    assert parse_view(f"{degrees}deg") == pytest.approx(vector)


def test_an_oblique_view_from_the_front_or_behind_keeps_the_head_to_the_right():
    for degrees in (45, -45):
        assert view_basis(axis_about_vertical(degrees)).right[0] > 0.5


def test_a_bad_angle_says_what_to_give():
    with pytest.raises(FitError, match="degrees about the vertical"):
        parse_view("forty")

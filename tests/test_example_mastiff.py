"""The shipped two-view example (Muybridge's plate 704): it loads, and its link is honest.

The plate's two rows of each frame number are the same instant, so the true link is
shift 0, forward. The link found on the stored fits is checked against what
``compute_link`` gives, and re-indexing one view's cycle must move the link with it.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from herdstudio.core import pipeline
from herdstudio.core.pose.posing import compute_link
from herdstudio.core.project.disk.io import load_project

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "mastiff-two-views"


@pytest.fixture(scope="module")
def project():
    return load_project(EXAMPLE)


def test_the_example_holds_both_views_cut_fitted_and_linked(project):
    assert list(project.views) == ["front", "rear"]
    for view in project.views.values():
        assert view.template == "dog" and not isinstance(view.axis, str)
        assert len(project.cycles[view.id].order) == 12
    assert len(project.snapshots) == len(project.fits) == 24
    assert project.link is not None and project.link.views == ("front", "rear")
    states = {e.state for e in pipeline.status(project)}  # nothing left for run or the GUI
    assert states == {"up to date"}


def rotated(project, k: int, *, reverse: bool = False):
    """A copy whose rear cycle starts k frames later (and plays backwards if asked)."""
    copy = replace(project, cycles=dict(project.cycles))
    order = list(project.cycles["rear"].order)
    order = order[k:] + order[:k]
    if reverse:
        order = order[::-1]
    copy.cycles["rear"] = replace(project.cycles["rear"], order=tuple(order))
    return copy


@pytest.mark.slow
def test_re_indexing_one_view_moves_the_link_with_it(project):
    stored = project.link
    again = compute_link(project)
    assert (again.shift, again.reversed) == (stored.shift, stored.reversed)
    moved = compute_link(rotated(project, 5))
    assert moved.reversed == stored.reversed
    assert moved.shift == (stored.shift - 5) % 12  # rear frame j is the old j + 5
    flipped = compute_link(rotated(project, 0, reverse=True))
    assert flipped.reversed != stored.reversed


@pytest.mark.xfail(
    strict=True,
    reason="plate 704's two oblique views share only the vertical; the link does not yet "
    "find the true shift 0 forward (see examples/mastiff-two-views/README.md)",
)
def test_the_link_finds_the_true_pairing(project):
    link = project.link
    assert (link.shift, link.reversed, link.ambiguous) == (0, False, False)

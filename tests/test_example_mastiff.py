"""The shipped two-view example (Muybridge's plate 704): it loads, and its link is honest.

The plate's two rows of each frame number are the same instant, so the true link is
shift 0, forward: the stored link must be that, not ambiguous; it is checked against what
``compute_link`` gives, and re-indexing one view's cycle (by every shift, both ways) must
move the link with it.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from herdstudio.core import pipeline
from herdstudio.core.pose.link_step import _view_cycle, compute_link
from herdstudio.core.pose.linking import (
    AMBIGUOUS_BELOW,
    _drawn,
    _silhouette_values,
    link_observables,
)
from herdstudio.core.pose.linking_shared import compared_direction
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


def test_the_link_finds_the_true_pairing(project):
    link = project.link
    assert (link.shift, link.reversed, link.ambiguous) == (0, False, False)
    assert link.method == "shared" and link.confidence >= AMBIGUOUS_BELOW


def test_every_re_indexing_of_the_rear_view_links_back_to_the_same_instants(project):
    """The rear cycle started k frames later, forwards and backwards: 24 links, all true.

    The observables are read once per view and permuted, as ``link_views`` would read
    them from the re-indexed cycle (the stored masks are not read 24 times).
    """
    front, rear = _view_cycle(project, "front"), _view_cycle(project, "rear")
    direction = compared_direction(front.axis, rear.axis)
    bones = [n for n in front.template.names if _drawn(front.template, n)]
    a, b = (_silhouette_values(v, direction, bones) for v in (front, rear))
    right = 0
    for k in range(12):
        for backwards in (False, True):
            order = np.roll(np.arange(12), -k)[:: -1 if backwards else 1]
            result = link_observables(a, b[order], direction=direction)
            where = np.argsort(order)  # where[i]: the position of instant i in the rear cycle
            truth = (int(where[0]), backwards)
            right += (result.shift, result.reversed) == truth and not result.ambiguous
    assert right == 24

"""The link on fits by the real fitter of a 3-D wing beat seen from the side and the front.

A smaller version of ``benchmarks/bench_link.py`` (which also covers side+top, lengths 8
and 12 and every shift): 8 phases per view, a lower fit budget.
"""

from __future__ import annotations

import pytest
from factories.link_synth import fitted_views, goose

from herdstudio.core.pose.linking import link_views

PHASES = 8


@pytest.fixture(scope="module")
def fits():
    template = goose()
    phases = [k / PHASES for k in range(PHASES)]
    return template, {v: fitted_views(template, v, phases, budget=2500) for v in ("side", "front")}


@pytest.mark.slow
@pytest.mark.parametrize("backwards", [False, True])
def test_side_and_front_fits_give_back_the_known_shift_and_direction(fits, backwards):
    template, views = fits
    side = views["side"].cycle(template, "side", range(PHASES))
    for shift in range(PHASES):
        order = [(shift + (-k if backwards else k)) % PHASES for k in range(PHASES)]
        front = views["front"].cycle(template, "front", order)
        shared = link_views(side, front)
        assert shared.method == "shared" and not shared.ambiguous
        assert (shared.shift, shared.reversed) == (
            (shift, True) if backwards else (-shift % 8, False)
        )
        report = link_views(side, front, method="report")
        assert report.ambiguous  # Eq. 8 on the same fits cannot tell the shifts apart

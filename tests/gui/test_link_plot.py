"""The link plot: both directions' costs, the chosen shift, the ambiguity warning."""

from __future__ import annotations

import numpy as np

from herdstudio.core.project.model import Link
from herdstudio.gui.panels.link_plot import CHOSEN_COLOR, LinkPlot


def _link(**changes) -> Link:
    values = {
        "views": ("side", "top"),
        "shift": 2,
        "reversed": True,
        "costs": (0.5, 0.4, 0.1, 0.4),
        "pairs": ((0, 2), (1, 1), (2, 0), (3, 3)),
        "inputs": "x",
        "method": "shared",
        "costs_forward": (0.6, 0.7, 0.6, 0.5),
        "costs_reversed": (0.5, 0.4, 0.1, 0.4),
        "confidence": 0.8,
        "ambiguous": False,
    }
    values.update(changes)
    return Link(**values)


def test_both_directions_are_drawn_and_the_chosen_shift_is_marked(qtbot):
    plot = LinkPlot()
    qtbot.addWidget(plot)
    plot.show_link(_link())
    np.testing.assert_allclose(plot.bars.opts["height"], [0.5, 0.4, 0.1, 0.4])
    np.testing.assert_allclose(plot.other_bars.opts["height"], [0.6, 0.7, 0.6, 0.5])
    chosen = plot.bars.opts["brushes"][2].color()
    assert chosen == CHOSEN_COLOR and plot.bars.opts["brushes"][0].color() != CHOSEN_COLOR
    title = plot.plotItem.titleLabel.text
    assert "shift 2 (backwards)" in title and "confidence 0.80" in title
    assert plot.warning == "" and "Ambiguous" not in title


def test_an_ambiguous_link_is_flagged_and_an_old_link_still_plots(qtbot):
    plot = LinkPlot()
    qtbot.addWidget(plot)
    plot.show_link(_link(confidence=0.02, ambiguous=True, method="report"))
    assert plot.warning.startswith("Ambiguous")
    assert "Ambiguous" in plot.plotItem.titleLabel.text and "Eq. 8" in plot.plotItem.titleLabel.text
    old = _link(reversed=False, costs_forward=(), costs_reversed=(), confidence=None)
    plot.show_link(old)
    assert plot.other_bars is None and len(plot.bars.opts["height"]) == 4 and not plot.warning
    plot.show_link(None)
    assert plot.bars is None and plot.other_bars is None

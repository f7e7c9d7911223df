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
    assert "shift 2 backwards" in title and "confidence 0.80" in title
    assert plot.toolTip().startswith("side ↔ top: Click a bar")
    assert plot.warning == "" and "mbiguous" not in title


def test_an_ambiguous_link_is_flagged_and_an_old_link_still_plots(qtbot):
    plot = LinkPlot()
    qtbot.addWidget(plot)
    plot.show_link(_link(confidence=0.02, ambiguous=True, method="report"))
    assert plot.warning.startswith("Ambiguous")
    assert "ambiguous" in plot.plotItem.titleLabel.text and "Eq. 8" in plot.plotItem.titleLabel.text
    assert "Ambiguous: another shift" in plot.toolTip()
    old = _link(reversed=False, costs_forward=(), costs_reversed=(), confidence=None)
    plot.show_link(old)
    assert plot.other_bars is None and len(plot.bars.opts["height"]) == 4 and not plot.warning
    plot.show_link(None)
    assert plot.bars is None and plot.other_bars is None


def _click(qtbot, plot, x: float) -> None:
    """A left click on the plot at view x, a tenth of the way up the view."""
    from PySide6.QtCore import QPointF, Qt

    low, high = plot.plotItem.vb.viewRange()[1]
    scene = plot.plotItem.vb.mapViewToScene(QPointF(x, low + 0.1 * (high - low)))
    qtbot.mouseClick(plot.viewport(), Qt.MouseButton.LeftButton, pos=plot.mapFromScene(scene))


def test_clicking_a_bar_picks_that_shift_and_direction_by_hand(qtbot):
    from herdstudio.core.pose.linking_cost import pick_shift

    plot = LinkPlot()
    qtbot.addWidget(plot)
    plot.resize(480, 280)
    plot.show()
    link = _link()
    plot.show_link(link)
    qtbot.waitExposed(plot)
    assert plot.bar_at(1.2) == (1, True) and plot.bar_at(0.8) == (1, False)
    assert plot.bar_at(1.5) is None and plot.bar_at(7.0) is None
    picked = []
    plot.shift_picked.connect(lambda s, r: picked.append((s, r)))
    _click(qtbot, plot, 3.2)  # the backwards bar of shift 3
    _click(qtbot, plot, 2.2)  # the chosen one: nothing to change
    assert picked == [(3, True)]
    by_hand = pick_shift(link, 0, False)
    assert by_hand.pairs == ((0, 0), (1, 1), (2, 2), (3, 3)) and by_hand.costs == (
        0.6,
        0.7,
        0.6,
        0.5,
    )
    assert by_hand.confidence is None and not by_hand.ambiguous
    plot.show_link(by_hand)
    assert "by hand" in plot.plotItem.titleLabel.text


def test_the_skeleton_panel_links_then_takes_a_hand_picked_shift_undoably(qtbot, tmp_path):
    from factories.synthetic_projects import horse_project
    from PySide6.QtCore import Qt

    from herdstudio.core.pose.fitting import angles_pose
    from herdstudio.core.pose.template_json import load_template
    from herdstudio.core.project.model import Cycle, Fit, Snapshot, View
    from herdstudio.gui.panels.skeleton_panel import SkeletonPanel
    from herdstudio.gui.session import Session
    from herdstudio.gui.workers import JobRunner

    project = horse_project(tmp_path / "proj", 3)
    project.views["top"] = View("top", "images/side.png", axis="top", template="horse")
    horse = load_template("horse")
    placement = {"tx": 70.0, "ty": 80.0, "scale": 28.0, "flip": 0.0}
    for k, sid in enumerate(list(project.snapshots)):
        old = project.snapshots[sid]
        project.snapshots[f"t{k}"] = Snapshot(f"t{k}", "top", old.mask, old.bbox)
        project.fits[sid] = Fit(
            sid, "horse", angles_pose(horse, {"elbow_r": 20.0 * k}, "side"), placement, 0.9, ""
        )
        top = angles_pose(horse, {"neck": 15.0 * k}, "top")
        project.fits[f"t{k}"] = Fit(f"t{k}", "horse", top, placement, 0.9, "")
    order = ("h01", "h02", "h03")
    project.cycles["side"] = Cycle("side", order, "full", 0, {}, (), order[:2], "")
    project.cycles["top"] = Cycle("top", ("t0", "t1", "t2"), "full", 0, {}, (), ("t0", "t1"), "")
    session, runner = Session(project), JobRunner()
    panel = SkeletonPanel(session, runner)
    qtbot.addWidget(panel)
    panel.resize(1200, 800)
    panel.show()
    page = panel.fit_page
    with qtbot.waitSignal(runner.finished, timeout=20000):
        qtbot.mouseClick(page.link_button, Qt.MouseButton.LeftButton)
    computed = session.project.link
    assert computed.method == "shared" and computed.confidence is not None
    target = (computed.shift + 1) % 3
    qtbot.waitExposed(page.link_plot)
    _click(qtbot, page.link_plot, target - 0.2)  # the forwards bar of another shift
    picked = session.project.link
    assert (picked.shift, picked.reversed) == (target, False) and picked.confidence is None
    assert picked.pairs[0] == (0, target)
    assert "by hand" in page.link_plot.plotItem.titleLabel.text
    session.undo_stack.undo()
    assert session.project.link is computed


def test_the_example_link_shows_its_method_shift_direction_and_confidence(qtbot):
    from pathlib import Path

    from herdstudio.core.project.disk.io import load_project

    example = Path(__file__).resolve().parents[2] / "examples" / "mastiff-two-views"
    link = load_project(example).link
    plot = LinkPlot()
    qtbot.addWidget(plot)
    plot.show_link(link)
    title = plot.plotItem.titleLabel.text
    direction = "backwards" if link.reversed else "forwards"
    assert f"shift {link.shift} {direction}" in title and "what both views see" in title
    assert f"confidence {link.confidence:.2f}" in title
    assert not link.ambiguous and "ambiguous link" not in title and not plot.warning

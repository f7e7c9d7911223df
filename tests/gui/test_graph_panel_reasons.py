"""The graph panel says why each snapshot is left out (shelf caption and tooltip) and how
good the cycle is (the Quality label)."""

from __future__ import annotations

import numpy as np
from PIL import Image
from PySide6.QtCore import Qt
from view_pose_synth import front_view, herd_project, lying

from herdstudio.core.project.model import View
from herdstudio.gui.panels.graph_panel import GraphPanel
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner


def test_the_shelf_gives_each_reason_and_the_panel_says_the_verdict(qtbot, tmp_path):
    project = herd_project({"front": front_view(28), "lying": lying(22)})
    Image.fromarray(np.full((100, 1400, 3), 200, np.uint8)).save(tmp_path / "photo.png")
    project.views["v"] = View("v", str(tmp_path / "photo.png"))
    session = Session(project)
    runner = JobRunner()
    panel = GraphPanel(session, runner)
    qtbot.addWidget(panel)
    panel.show()
    assert "No verdict yet" in panel.quality_label.text()
    with qtbot.waitSignal(runner.finished, timeout=60000):
        qtbot.mouseClick(panel.recompute_button, Qt.MouseButton.LeftButton)
    runner.wait(30000)
    shelf = {
        panel.shelf.item(r).data(Qt.ItemDataRole.UserRole): panel.shelf.item(r)
        for r in range(panel.shelf.count())
    }
    assert set(shelf) >= {"front", "lying"}
    assert shelf["front"].text() == "front/rear"
    assert "seen from the front or from behind" in shelf["front"].toolTip()
    assert shelf["lying"].text() == "lying" and "lying down" in shelf["lying"].toolTip()
    text = panel.quality_label.text()
    assert any(v in text for v in ("Smooth", "Uneven", "Jerky", "No clear motion")), text
    assert "frames" in text and "median" in text

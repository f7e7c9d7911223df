"""The graph panel's reasons, staleness and layout come from the worker, not the GUI thread."""

import pytest
from factories.shell_helpers import shown
from factories.synthetic_projects import ellipse_project
from PySide6.QtCore import Qt

from herdstudio.gui.panels import graph_facts as facts_module
from herdstudio.gui.panels.graph_panel import GraphPanel
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner


def _record_gui_computations(monkeypatch) -> list[str]:
    """Every later computation of the facts by the panel's cache (the GUI thread's path)."""
    calls: list[str] = []
    real = facts_module.graph_facts

    def recorder(project, view_id, positions=None):
        calls.append(view_id)
        return real(project, view_id, positions)

    monkeypatch.setattr(facts_module, "graph_facts", recorder)
    return calls


@pytest.mark.slow
def test_recompute_hands_the_graph_facts_over_with_its_result(qtbot, tmp_path, monkeypatch):
    session = Session(ellipse_project(tmp_path / "proj", 8))
    runner = JobRunner()
    panel = shown(qtbot, GraphPanel(session, runner), (1300, 850))
    calls = _record_gui_computations(monkeypatch)
    with qtbot.waitSignal(runner.finished, timeout=30000):
        qtbot.mouseClick(panel.recompute_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: panel.graph.is_drawn, timeout=10000)
    runner.wait(30000)
    cycle = session.project.cycles["side"]
    assert panel.strip.ids() == cycle.order
    assert set(panel.graph.node_items) == set(session.project.distances["side"].snapshot_ids)
    assert panel.facts.holds(session.project, "side")
    assert calls == []  # the refresh after the recompute only looked the facts up
    session.undo_stack.undo()  # back to no cycle: the panel works that state out itself
    assert "side" not in session.project.cycles


@pytest.mark.slow
def test_a_hidden_panel_works_the_facts_out_in_the_background(qtbot, tmp_path, monkeypatch):
    session = Session(ellipse_project(tmp_path / "proj", 8))
    runner = JobRunner()
    panel = shown(qtbot, GraphPanel(session, runner), (1300, 850))
    with qtbot.waitSignal(runner.finished, timeout=30000):
        qtbot.mouseClick(panel.recompute_button, Qt.MouseButton.LeftButton)
    runner.wait(30000)
    panel.hide()
    sid = session.project.cycles["side"].order[0]
    panel.editor.leave_out("side", sid)  # as the cycle strip's Delete does
    qtbot.waitUntil(lambda: panel.facts.holds(session.project, "side"), timeout=30000)
    calls = _record_gui_computations(monkeypatch)
    panel.show()
    qtbot.waitUntil(lambda: panel.graph.is_drawn, timeout=10000)
    assert calls == []
    assert sid in panel.shelf.ids() and sid not in panel.strip.ids()
    assert session.project.snapshots[sid].excluded
    runner.wait(30000)

"""Ordering a big flock from the GUI: the job reports progress and Stop ends it, the heading
step included (it checks the stop flag between snapshots). Every wait is event-driven with a
generous time-out; nothing here measures the wall clock."""

import threading

import numpy as np
import pytest
from factories.synthetic_projects import ellipse_project
from PySide6.QtCore import Qt

from herdstudio.core.order import ordering
from herdstudio.core.pose import heading
from herdstudio.core.project.model import Distances
from herdstudio.gui.job_status import JobStatus
from herdstudio.gui.panels.graph_panel import GraphPanel
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner

N = 300
HEADING_SHARE = 1 / 3  # the heading step's share of the ordering job (heading, distances, cycle)


def loop_matrix(n: int) -> np.ndarray:
    """Distances of points round a noisy loop: a gait-like graph with a long search."""
    rng = np.random.default_rng(0)
    t = rng.random(n) * 2 * np.pi
    points = np.column_stack([np.cos(t), np.sin(t), 0.3 * np.sin(2 * t)])
    points += 0.08 * rng.normal(size=(n, 3))
    return np.linalg.norm(points[:, None] - points[None], axis=2)


def flock(qtbot, tmp_path):
    """A 300-snapshot project (distances up to date), its panel, status and progress log."""
    project = ellipse_project(tmp_path / "proj", N)
    ids = tuple(s.id for s in project.snapshots_of("side"))
    inputs = ordering.distances_inputs(project, "side")
    project.distances["side"] = Distances(ids, loop_matrix(N), inputs=inputs)
    session = Session(project)
    runner = JobRunner()
    panel = GraphPanel(session, runner)
    status = JobStatus(runner)
    qtbot.addWidget(panel)
    qtbot.addWidget(status)
    seen: list[tuple[int, int]] = []
    runner.progress.connect(lambda _name, done, total: seen.append((done, total)))
    return session, runner, panel, status, seen


@pytest.mark.slow
def test_stop_ends_the_ordering_of_300_snapshots(qtbot, tmp_path):
    session, runner, panel, status, seen = flock(qtbot, tmp_path)
    qtbot.mouseClick(panel.recompute_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: len({done for done, _ in seen}) >= 3, timeout=120000)
    assert status.isVisible() and status.current
    with qtbot.waitSignal(runner.finished, timeout=120000):
        qtbot.mouseClick(status.stop, Qt.MouseButton.LeftButton)
    assert "side" not in session.project.cycles  # a stopped job changes nothing
    assert session.undo_stack.count() == 0
    assert all(0 <= done <= total for done, total in seen)
    runner.wait(60000)


@pytest.mark.slow
def test_stop_during_the_heading_step_ends_the_job_and_changes_nothing(
    qtbot, tmp_path, monkeypatch
):
    session, runner, panel, status, seen = flock(qtbot, tmp_path)
    flags = {sid: s.flipped for sid, s in session.project.snapshots.items()}
    started: list[int] = []
    stop_pressed = threading.Event()
    cues = heading._estimate

    def third_waits_for_stop(*args, **kwargs):
        """Each snapshot's cues; the third waits until Stop is pressed (never forever)."""
        started.append(len(started))
        if len(started) == 3:
            stop_pressed.wait(120)
        return cues(*args, **kwargs)

    monkeypatch.setattr(heading, "_estimate", third_waits_for_stop)
    qtbot.mouseClick(panel.recompute_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: len(started) == 3, timeout=120000)
    assert any(0 < done < HEADING_SHARE * total for done, total in seen)  # heading reports
    with qtbot.waitSignal(runner.finished, timeout=120000):
        qtbot.mouseClick(status.stop, Qt.MouseButton.LeftButton)
        stop_pressed.set()
    assert len(started) == 3  # it stopped inside the third snapshot: no fourth was begun
    assert all(done < HEADING_SHARE * total for done, total in seen)  # heading never finished
    project = session.project
    assert "side" not in project.cycles and "side" not in project.headings
    assert {sid: s.flipped for sid, s in project.snapshots.items()} == flags
    assert session.undo_stack.count() == 0
    runner.wait(60000)

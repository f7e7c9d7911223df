"""Ordering a big flock from the GUI: the job reports progress and Stop ends it promptly."""

import time

import numpy as np
from PySide6.QtCore import Qt
from synthetic_projects import ellipse_project

from herdstudio.core.order import ordering
from herdstudio.core.project.model import Distances
from herdstudio.gui.job_status import JobStatus
from herdstudio.gui.panels.graph_panel import GraphPanel
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner

N = 300


def loop_matrix(n: int) -> np.ndarray:
    """Distances of points round a noisy loop: a gait-like graph with a long search."""
    rng = np.random.default_rng(0)
    t = rng.random(n) * 2 * np.pi
    points = np.column_stack([np.cos(t), np.sin(t), 0.3 * np.sin(2 * t)])
    points += 0.08 * rng.normal(size=(n, 3))
    return np.linalg.norm(points[:, None] - points[None], axis=2)


def test_stop_ends_the_ordering_of_300_snapshots(qtbot, tmp_path):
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
    qtbot.mouseClick(panel.recompute_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: len({done for done, _ in seen}) >= 3, timeout=20000)
    assert status.isVisible() and status.current
    started = time.perf_counter()
    with qtbot.waitSignal(runner.finished, timeout=5000):
        qtbot.mouseClick(status.stop, Qt.MouseButton.LeftButton)
    assert time.perf_counter() - started < 3.0
    assert "side" not in session.project.cycles  # a stopped job changes nothing
    assert session.undo_stack.count() == 0
    assert all(0 <= done <= total for done, total in seen)
    runner.wait(10000)

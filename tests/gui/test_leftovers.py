"""The GUI suite's guard (tests/gui/conftest.py) fails a test that leaves Qt work running."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

LEAKY = """
from PySide6.QtCore import QThread, QThreadPool, QTimer
from PySide6.QtWidgets import QWidget
import time

def test_leaves_a_timer(qtbot):
    test_leaves_a_timer.timer = QTimer()
    test_leaves_a_timer.timer.start(1000)

def test_leaves_a_job():
    test_leaves_a_job.pool = pool = QThreadPool()
    pool.start(lambda: time.sleep(1.0))

def test_leaves_a_thread():
    test_leaves_a_thread.thread = thread = QThread()
    thread.start()

def test_a_widget_timer_goes_with_its_widget(qtbot):
    widget = QWidget()
    qtbot.addWidget(widget)
    QTimer(widget).start(1000)

def test_leaves_a_herdstudio_job():
    from herdstudio.gui.workers import JobRunner

    test_leaves_a_herdstudio_job.runner = runner = JobRunner()
    runner.run("slow", lambda progress: time.sleep(1.0))

def test_a_herdstudio_job_that_handed_over_its_result_is_fine(qtbot):
    from herdstudio.gui.workers import JobRunner

    runner = JobRunner()
    with qtbot.waitSignal(runner.finished, timeout=5000):
        runner.run("quick", lambda progress: "done")
    test_a_herdstudio_job_that_handed_over_its_result_is_fine.runner = runner

def test_a_stopped_timer_is_fine(qtbot):
    timer = QTimer()
    timer.start(1000)
    timer.stop()
    test_a_stopped_timer_is_fine.timer = timer
"""


def test_a_test_that_leaves_a_timer_a_thread_or_a_job_running_fails(tmp_path):
    shutil.copy(HERE / "conftest.py", tmp_path / "conftest.py")
    (tmp_path / "test_leaky.py").write_text(LEAKY)
    env = {**os.environ, "QT_QPA_PLATFORM": "offscreen"}
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rA", str(tmp_path)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
    )
    out = result.stdout
    assert "7 passed, 4 errors" in out, out  # a teardown error each for the four leaky tests
    assert "ERROR at teardown of test_leaves_a_timer" in out
    assert "the test left running: QTimer (every 1000 ms)" in out
    assert "ERROR at teardown of test_leaves_a_job" in out
    assert "the test left running: QThreadPool (1 job(s) running)" in out
    assert "ERROR at teardown of test_leaves_a_herdstudio_job" in out
    assert "ERROR at teardown of test_a_herdstudio_job_that" not in out  # its thread returns
    assert "ERROR at teardown of test_leaves_a_thread" in out
    assert "the test left running: QThread\n" in out

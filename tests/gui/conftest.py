"""GUI test set-up: a test fails when it leaves a QTimer, QThread or pooled job running,
and no test's verdict depends on how busy the machine is.

A timer or worker that outlives its test fires into the next one (or into a deleted
widget), which makes GUI suites flaky in ways no single test shows. So every QTimer,
QThread and QThreadPool a test starts (their ``start()`` from Python; the static
``QTimer.singleShot`` is not seen) is remembered, and after the test (once pytest-qt has
closed its widgets and Qt has deleted what was scheduled for deletion) any that is still
active fails the test, naming what it belongs to, and is stopped: a herdstudio job is
cancelled, and every wait for one is bounded (``STOP_WAIT_MS``), so a failing test fails
alone and never holds up the suite.

Every pytest-qt wait (``waitSignal``, ``waitUntil``, ...) and every ``JobRunner.wait``
gets ``WAIT_SCALE`` times its timeout (at most ``WAIT_CAP_MS``, never less than asked):
the timeouts in the tests are what a quiet machine needs, and a machine ten times slower
(a loaded CI box) passes too.
A wait that succeeds returns as soon as its event comes, so a quiet machine loses nothing.

It also holds the fixtures several GUI test files share (``desktop_font``, ``herd``,
``fitted``), built on ``factories.shell_helpers``; they import it when used, so this file
also works alone (``test_leftovers`` runs its guard in a folder of its own).
"""

from __future__ import annotations

import gc
import os
import weakref
from collections.abc import Iterator

import pytest
import shiboken6
from PySide6.QtCore import QCoreApplication, QEvent, QObject, Qt, QThread, QThreadPool, QTimer
from PySide6.QtGui import QFont
from pytestqt.qtbot import QtBot

WAIT_SCALE = float(os.environ.get("HERDSTUDIO_TEST_WAIT_SCALE", "10"))
"""How many times longer than its stated timeout a test waits for an event."""
WAIT_CAP_MS = 180_000
"""The longest a scaled wait lasts (a stated timeout above it is kept as it is)."""
STOP_WAIT_MS = 10_000
"""How long the leftover check waits for a cancelled job or a quit thread to end."""
_WAITS = ("waitSignal", "waitSignals", "waitUntil", "waitCallback", "waitExposed", "waitActive")


def scaled_timeout(timeout: int) -> int:
    """A test's stated timeout (ms) made generous for a busy machine."""
    return max(timeout, min(int(timeout * WAIT_SCALE), WAIT_CAP_MS))


@pytest.fixture(autouse=True)
def generous_waits(monkeypatch) -> None:
    """Scale the timeout of every pytest-qt and job-runner wait (see ``scaled_timeout``)."""
    for name in _WAITS:
        original = getattr(QtBot, name)

        def wait(self, *args, _original=original, timeout: int = 5000, **kwargs):
            return _original(self, *args, timeout=scaled_timeout(timeout), **kwargs)

        monkeypatch.setattr(QtBot, name, wait)
    from herdstudio.gui.workers import JobRunner

    def wait_for_jobs(self, msecs: int = -1, _original=JobRunner.wait) -> bool:
        return _original(self, scaled_timeout(msecs) if msecs > 0 else msecs)

    monkeypatch.setattr(JobRunner, "wait", wait_for_jobs)


def _describe(obj: QObject) -> str:
    owner = obj.parent()
    where = f" of {type(owner).__name__} {owner.objectName()!r}" if owner is not None else ""
    if isinstance(obj, QTimer):
        return f"QTimer{where} (every {obj.interval()} ms)"
    if isinstance(obj, QThreadPool):
        return f"QThreadPool{where} ({obj.activeThreadCount()} job(s) running)"
    return f"{type(obj).__name__}{where}"


def _running(obj: QObject, jobs: list) -> bool:
    """Whether ``obj`` still runs; a pool whose herdstudio jobs have all handed over their
    outcome is only returning its thread (on a busy machine that can take a moment)."""
    if not shiboken6.isValid(obj):
        return False  # deleted with its widget
    if isinstance(obj, QTimer):
        return obj.isActive()
    if isinstance(obj, QThreadPool):
        ours = [job for pool, job in jobs if pool is obj]
        if ours and all(job.ended.is_set() for job in ours):
            return not obj.waitForDone(STOP_WAIT_MS)
        return obj.activeThreadCount() > 0
    return obj.isRunning()


@pytest.fixture(autouse=True)
def nothing_left_running(qapp, monkeypatch) -> Iterator[None]:
    """Fail the test if a timer, thread or pooled job it started still runs after it."""
    started: weakref.WeakSet[QObject] = weakref.WeakSet()
    jobs: list = []  # (pool, herdstudio job) handed to it: cancelled if left running
    for cls in (QTimer, QThread, QThreadPool):
        original = cls.start

        def start(self, *args, _original=original, **kwargs):
            started.add(self)
            jobs.extend((self, a) for a in args if hasattr(a, "ended") and hasattr(a, "cancel"))
            return _original(self, *args, **kwargs)

        monkeypatch.setattr(cls, "start", start)
    yield
    QCoreApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete)
    qapp.processEvents()
    gc.collect()
    left = [obj for obj in list(started) if _running(obj, jobs)]
    names = sorted(_describe(obj) for obj in left)
    if left:
        for _pool, job in jobs:  # a job that checks its progress stops at the next step
            job.cancel()
    stuck = [_describe(obj) for obj in left if not _stop(obj)]  # so none fires into the next
    if names:
        still = f" (still running after {STOP_WAIT_MS / 1000:g} s: {'; '.join(stuck)})"
        pytest.fail(
            f"the test left running: {'; '.join(names)}{still if stuck else ''}", pytrace=False
        )


def _stop(obj: QObject) -> bool:
    """Stop a timer, or cancel-and-wait (bounded) for a pool or a thread; True if stopped."""
    if isinstance(obj, QTimer):
        obj.stop()
        return True
    if isinstance(obj, QThreadPool):
        return obj.waitForDone(STOP_WAIT_MS)
    obj.quit()
    return obj.wait(STOP_WAIT_MS)


@pytest.fixture
def desktop_font(qapp) -> Iterator[None]:
    """A 12 pt UI font, as on a typical desktop (offscreen Qt defaults to 9 pt)."""
    old = qapp.font()
    font = QFont(old)
    font.setPointSizeF(12.0)
    qapp.setFont(font)
    yield
    qapp.setFont(old)


@pytest.fixture
def pair(qtbot, tmp_path):
    """A cut panel shown on a cow and a calf of one colour, touching, and their true labels
    (``herd_synth.two_touching``)."""
    from factories.herd_synth import two_touching
    from factories.shell_helpers import one_view_project, shown_cut_panel, write_photo

    from herdstudio.gui.session import Session

    image, truth = two_touching()
    session = Session(one_view_project(write_photo(tmp_path / "pair.png", image)))
    panel, runner = shown_cut_panel(qtbot, session)
    yield panel, truth
    runner.wait(5000)


@pytest.fixture
def herd(qtbot, tmp_path):
    """A cut panel shown on a photo of four animals in a bush, and the animals' boxes and
    masks (``shell_helpers.shown_herd``)."""
    from factories.shell_helpers import shown_herd

    panel, runner, animals = shown_herd(qtbot, tmp_path)
    yield panel, animals
    runner.wait(5000)


@pytest.fixture
def fitted(qtbot, tmp_path):
    """A one-view project, its skeleton panel active on screen, h01 fitted with Fit: the
    session, the runner and the fit page."""
    from factories.shell_helpers import shown
    from factories.synthetic_projects import horse_project

    from herdstudio.gui.panels.skeleton_panel import SkeletonPanel
    from herdstudio.gui.session import Session
    from herdstudio.gui.workers import JobRunner

    session = Session(horse_project(tmp_path / "proj", 3))
    runner = JobRunner()
    panel = shown(qtbot, SkeletonPanel(session, runner), (1200, 800), active=True)
    page = panel.fit_page
    with qtbot.waitSignal(runner.finished, timeout=20000):
        qtbot.mouseClick(page.fit_button, Qt.MouseButton.LeftButton)
    yield session, runner, page
    runner.wait(20000)

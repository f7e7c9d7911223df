"""GUI test set-up: a test fails when it leaves a QTimer, QThread or pooled job running.

A timer or worker that outlives its test fires into the next one (or into a deleted
widget), which makes GUI suites flaky in ways no single test shows. So every QTimer,
QThread and QThreadPool a test starts (their ``start()`` from Python; the static
``QTimer.singleShot`` is not seen) is remembered, and after the test (once pytest-qt has
closed its widgets and Qt has deleted what was scheduled for deletion) any that is still
active fails the test, naming what it belongs to, and is stopped.
"""

from __future__ import annotations

import gc
import weakref
from collections.abc import Iterator

import pytest
import shiboken6
from PySide6.QtCore import QCoreApplication, QEvent, QObject, QThread, QThreadPool, QTimer


def _describe(obj: QObject) -> str:
    owner = obj.parent()
    where = f" of {type(owner).__name__} {owner.objectName()!r}" if owner is not None else ""
    if isinstance(obj, QTimer):
        return f"QTimer{where} (every {obj.interval()} ms)"
    if isinstance(obj, QThreadPool):
        return f"QThreadPool{where} ({obj.activeThreadCount()} job(s) running)"
    return f"{type(obj).__name__}{where}"


def _running(obj: QObject) -> bool:
    if not shiboken6.isValid(obj):
        return False  # deleted with its widget
    if isinstance(obj, QTimer):
        return obj.isActive()
    if isinstance(obj, QThreadPool):
        return obj.activeThreadCount() > 0
    return obj.isRunning()


@pytest.fixture(autouse=True)
def nothing_left_running(qapp, monkeypatch) -> Iterator[None]:
    """Fail the test if a timer, thread or pooled job it started still runs after it."""
    started: weakref.WeakSet[QObject] = weakref.WeakSet()
    for cls in (QTimer, QThread, QThreadPool):
        original = cls.start

        def start(self, *args, _original=original, **kwargs):
            started.add(self)
            return _original(self, *args, **kwargs)

        monkeypatch.setattr(cls, "start", start)
    yield
    QCoreApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete)
    qapp.processEvents()
    gc.collect()
    left = [obj for obj in list(started) if _running(obj)]
    names = sorted(_describe(obj) for obj in left)
    for obj in left:  # stop them, so they do not fire into the next test
        _stop(obj)
    if names:
        pytest.fail(f"the test left running: {'; '.join(names)}", pytrace=False)


def _stop(obj: QObject) -> None:
    if isinstance(obj, QTimer):
        obj.stop()
    elif isinstance(obj, QThreadPool):
        obj.waitForDone()
    else:
        obj.quit()
        obj.wait()

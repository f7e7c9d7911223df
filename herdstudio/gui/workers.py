"""Long work off the GUI thread: one ``JobRunner`` runs named jobs in a thread pool.

A job is a plain function ``fn(progress)`` over the core; ``progress(done, total)`` reports
to the status bar and raises ``Cancelled`` once the job is cancelled. The result is handed
to ``on_done`` on the GUI thread, which then pushes a command to the session; workers never
touch widgets or the undo stack.
"""

from __future__ import annotations

import threading
import traceback
from collections.abc import Callable
from typing import Any

import shiboken6
from PySide6.QtCore import QObject, QRunnable, QThreadPool, Signal, Slot

from herdstudio.core.errors import Cancelled, HerdstudioError


class _Signals(QObject):
    progress = Signal(int, int)
    done = Signal(object)
    failed = Signal(str)
    cancelled = Signal()


class Job(QRunnable):
    """One background call; its signals are delivered on the thread that owns them."""

    def __init__(self, name: str, fn: Callable[[Callable[[int, int], None]], Any]) -> None:
        super().__init__()
        self.name = name
        self.signals = _Signals()
        self._fn = fn
        self._cancel = threading.Event()
        self.ended = threading.Event()
        """Set when ``run`` has its outcome, just before handing it over (the pool thread
        then only emits it and returns)."""
        self.setAutoDelete(False)

    def cancel(self) -> None:
        """Ask the job to stop at its next progress report."""
        self._cancel.set()

    @property
    def is_cancelled(self) -> bool:
        return self._cancel.is_set()

    def _progress(self, done: int, total: int) -> None:
        if self._cancel.is_set() or not self._emit("progress", int(done), int(total)):
            raise Cancelled(f"{self.name} cancelled")

    def _emit(self, signal: str, *args: Any) -> bool:
        """Emit ``signal`` if anyone can still receive it; False once the window that asked
        is gone (Qt deleted the signals' object at shutdown: there is nothing left to tell)."""
        if not shiboken6.isValid(self.signals):
            return False
        try:
            getattr(self.signals, signal).emit(*args)
        except RuntimeError:  # deleted between the check and the emit
            return False
        return True

    @Slot()
    def run(self) -> None:
        try:
            signal, args = self._outcome()
        finally:
            self.ended.set()  # before the hand-over: whoever sees the outcome sees ``ended``
        self._emit(signal, *args)

    def _outcome(self) -> tuple[str, tuple]:
        """The name of the signal that reports how the call ended, and its arguments."""
        try:
            result = self._fn(self._progress)
        except Cancelled:
            return "cancelled", ()
        except HerdstudioError as error:
            return "failed", (str(error),)
        except Exception as error:  # a bug: report it with its traceback, never crash
            return "failed", (f"{error!r}\n\n{traceback.format_exc()}",)
        if self._cancel.is_set():
            return "cancelled", ()
        return "done", (result,)


class JobRunner(QObject):
    """Runs named jobs; a new job with the name of a running one cancels the old one.

    Signals: ``started(name)``, ``progress(name, done, total)``, ``finished(name)`` (after
    success, failure or cancel), ``failed(name, message)``.
    """

    started = Signal(str)
    progress = Signal(str, int, int)
    finished = Signal(str)
    failed = Signal(str, str)

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.pool = QThreadPool(self)
        self.pool.setMaxThreadCount(2)
        self.jobs: dict[str, Job] = {}

    def run(
        self,
        name: str,
        fn: Callable[[Callable[[int, int], None]], Any],
        on_done: Callable[[Any], None] | None = None,
        on_failed: Callable[[str], None] | None = None,
    ) -> Job:
        """Start ``fn(progress)`` in the pool; ``on_done(result)`` (or ``on_failed(message)``)
        runs on the GUI thread (both are connected before the job starts: a job that fails
        at once is never missed)."""
        self.cancel(name)
        job = Job(name, fn)
        self.jobs[name] = job
        job.signals.progress.connect(lambda d, t: self.progress.emit(name, d, t))
        if on_done is not None:
            job.signals.done.connect(on_done)
        if on_failed is not None:
            job.signals.failed.connect(on_failed)
        job.signals.failed.connect(lambda message: self.failed.emit(name, message))
        for signal in (job.signals.done, job.signals.failed, job.signals.cancelled):
            signal.connect(lambda *_: self._finish(job))
        self.started.emit(name)
        self.pool.start(job)
        return job

    def cancel(self, name: str) -> None:
        """Cancel the running job of that name, if any."""
        job = self.jobs.get(name)
        if job is not None:
            job.cancel()

    def is_running(self, name: str | None = None) -> bool:
        """Whether a job (of that name, or any) is still running."""
        return name in self.jobs if name else bool(self.jobs)

    def wait(self, msecs: int = -1) -> bool:
        """Block until every job has ended (for shutdown and tests)."""
        return self.pool.waitForDone(msecs)

    def _finish(self, job: Job) -> None:
        if self.jobs.get(job.name) is job:
            del self.jobs[job.name]
        self.finished.emit(job.name)

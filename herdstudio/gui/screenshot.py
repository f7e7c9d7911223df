"""Rendering the application to a PNG (``herdstudio gui --screenshot``), for the README."""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path

from PySide6.QtWidgets import QApplication

from herdstudio.core.errors import HerdstudioError
from herdstudio.core.pipeline import run_pipeline
from herdstudio.core.project.model import Project
from herdstudio.gui.main_window import MainWindow

log = logging.getLogger(__name__)


def compute_missing(project: Project, panel: str) -> None:
    """Compute, in memory only, the results ``panel`` shows that are missing or stale.

    The cut and graph panels need each view's distances and cycle; the skeleton and
    playback panels the fits too (``run_pipeline(save=False)``). Fresh results are
    reused and nothing is written into the project folder. A step that fails is reported
    on stderr and the screenshot still shows what there is.
    """
    steps = [lambda: run_pipeline(project, save=False)]
    if panel not in ("skeleton", "playback"):
        orderable = [
            v for v in project.views if len(project.snapshots_of(v, include_excluded=False)) >= 3
        ]
        steps = [
            lambda v=v: run_pipeline(
                project, ("distances", "cycle"), views=[v], sprites=False, save=False
            )
            for v in orderable
        ]
    for step in steps:
        try:
            step()
        except HerdstudioError as error:
            sys.stderr.write(f"herdstudio: the {panel} panel shows partial results: {error}\n")


def _settle(window: MainWindow, timeout: float) -> None:
    """Process events until no background job runs (photo loading, GrabCut...)."""
    app = QApplication.instance()
    deadline = time.monotonic() + timeout
    for _ in range(5):
        app.processEvents()
    while window.runner.is_running() and time.monotonic() < deadline:
        window.runner.wait(50)
        app.processEvents()
    for _ in range(5):
        app.processEvents()


def prepare_window(
    project: Path | None, panel: str, *, size: tuple[int, int], timeout: float = 120.0
) -> MainWindow:
    """A window on ``project`` showing ``panel``, results computed, first snapshot selected."""
    window = MainWindow()
    errors: list[str] = []
    window.show_error = lambda title, message: errors.append(f"{title}: {message}")  # type: ignore[method-assign]
    window.resize(*size)
    if project is not None:
        if not window.document.open_project(project):
            raise HerdstudioError("; ".join(errors) or f"{project}: cannot open the project")
        compute_missing(window.session.project, panel)
        window.session.set_project(window.session.project)
    window.show_panel(panel)
    window.show()
    _settle(window, timeout)
    first = next(iter(window.session.project.snapshots), None)
    shown = window.panels[panel]
    if first is not None:
        select = getattr(shown, "select_snapshot", None)
        if callable(select):
            select(first)
    _settle(window, timeout)
    for error in errors:
        log.warning("%s", error)
    return window


def render_window(window: MainWindow, out: Path) -> None:
    """Grab the window's pixels into a PNG."""
    out.parent.mkdir(parents=True, exist_ok=True)
    if not window.grab().save(str(out), "PNG"):
        raise HerdstudioError(f"{out}: cannot write the screenshot")

"""Helpers of the shell's GUI tests: photos to cut, projects, widgets shown on screen,
mouse gestures on a canvas, a clock the test moves."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image
from PySide6.QtCore import QPointF, Qt
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QWidget

from factories import herd_synth
from factories.synthetic_projects import ellipse_project, ordered_cycle
from herdstudio.core.project.model import Project, View
from herdstudio.gui.cut.panel import CutPanel
from herdstudio.gui.export_dialog import ExportDialog
from herdstudio.gui.panels.playback_panel import PlaybackPanel
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "muybridge-gallop"


def herd_photo(width: int = 320, height: int = 220, seed: int = 0) -> np.ndarray:
    """A light, slightly noisy field with two dark 'animals' (ellipses) on it."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:height, 0:width]
    image = np.empty((height, width, 3), np.float64)
    image[...] = (190, 200, 160)
    image += rng.normal(0, 6, image.shape)
    for cx, cy, rx, ry in ((0.3, 0.5, 0.14, 0.18), (0.72, 0.5, 0.12, 0.16)):
        inside = ((xx - cx * width) / (rx * width)) ** 2 + (
            (yy - cy * height) / (ry * height)
        ) ** 2 < 1
        image[inside] = (60, 40, 30) + rng.normal(0, 6, (int(inside.sum()), 3))
    return np.clip(image, 0, 255).astype(np.uint8)


def animal_rect(width: int = 320, height: int = 220) -> tuple[int, int, int, int]:
    """A rectangle around the first animal of ``herd_photo``."""
    return int(0.12 * width), int(0.26 * height), int(0.36 * width), int(0.48 * height)


def write_photo(path: Path, array: np.ndarray | None = None) -> Path:
    Image.fromarray(herd_photo() if array is None else array).save(path)
    return path


def one_view_project(photo: Path) -> Project:
    return Project(views={"side": View(id="side", image=str(photo), axis="side")})


def ordered_session(folder: Path, n: int = 6) -> Session:
    """A session on ``n`` ellipse snapshots of one view, ordered in their true cycle."""
    project = ellipse_project(folder, n)
    project.cycles["side"] = ordered_cycle(project, "side")
    return Session(project)


def shown(qtbot, widget: QWidget, size: tuple[int, int] | None = None, *, active: bool = False):
    """``widget`` handed to qtbot (closed after the test), resized, shown and exposed; with
    ``active``, also the active window (so its keyboard shortcuts reach it)."""
    qtbot.addWidget(widget)
    if size is not None:
        widget.resize(*size)
    widget.show()
    qtbot.waitExposed(widget)
    if active:
        widget.activateWindow()
        qtbot.waitUntil(lambda: QApplication.activeWindow() is widget, timeout=3000)
    return widget


class FakeClock:
    """A clock the test moves by hand (``now`` in seconds): playback never reads the time."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def shown_playback_panel(
    qtbot, session: Session, size: tuple[int, int] = (1000, 600), *, active: bool = False
) -> tuple[PlaybackPanel, JobRunner]:
    """A playback panel on ``session`` with a ``FakeClock``, shown once its playback is
    built, and its job runner (wait on it at teardown)."""
    runner = JobRunner()
    panel = PlaybackPanel(session, runner)
    panel.clock = FakeClock()
    shown(qtbot, panel, size, active=active)
    qtbot.waitUntil(lambda: panel.playback is not None, timeout=20000)
    return panel, runner


def shown_cut_panel(
    qtbot, session: Session, size: tuple[int, int] = (1000, 600)
) -> tuple[CutPanel, JobRunner]:
    """A cut panel on ``session``, shown at ``size`` with its photo loaded, fitted and
    focused, and its job runner (wait on it at teardown)."""
    runner = JobRunner()
    panel = CutPanel(session, runner)
    qtbot.addWidget(panel)
    panel.resize(*size)
    with qtbot.waitSignal(panel.image_loaded, timeout=5000):
        panel.show()
    panel.canvas.fit_to_window()
    panel.canvas.setFocus()
    return panel, runner


def export_dialog(qtbot, session: Session, **kwargs) -> tuple[ExportDialog, JobRunner]:
    """The export dialog on ``session`` (handed to qtbot, not shown) and its job runner."""
    runner = JobRunner()
    dialog = ExportDialog(session, runner, **kwargs)
    qtbot.addWidget(dialog)
    return dialog, runner


def shown_herd(
    qtbot, folder: Path, size: tuple[int, int] = (1000, 600)
) -> tuple[CutPanel, JobRunner, list]:
    """A cut panel shown on a photo (written into ``folder``) of four animals in a bush, its
    runner, and the animals' ``(box, truth mask)`` (``herd_synth.herd_photo``)."""
    image, animals = herd_synth.herd_photo(np.random.default_rng(5), count=4, bush=(70, 110, 50))
    session = Session(one_view_project(write_photo(folder / "herd.png", image)))
    panel, runner = shown_cut_panel(qtbot, session, size)
    return panel, runner, animals


def drag(
    canvas, points_xy, button=Qt.MouseButton.LeftButton, modifier=Qt.KeyboardModifier.NoModifier
):
    """Press at the first image point, move through the others, release at the last."""
    viewport = canvas.viewport()
    view_points = [canvas.mapFromScene(QPointF(float(x), float(y))) for x, y in points_xy]
    QTest.mousePress(viewport, button, modifier, view_points[0])
    for point in view_points[1:]:
        QTest.mouseMove(viewport, point)
    QTest.mouseRelease(viewport, button, modifier, view_points[-1])


def click(canvas, x, y, button=Qt.MouseButton.LeftButton):
    viewport = canvas.viewport()
    point = canvas.mapFromScene(QPointF(float(x), float(y)))
    QTest.mousePress(viewport, button, Qt.KeyboardModifier.NoModifier, point)
    QTest.mouseRelease(viewport, button, Qt.KeyboardModifier.NoModifier, point)


def line(a, b, n=8):
    return [(a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t) for t in np.linspace(0, 1, n)]


def bone_point(canvas, parent: str, child: str, t: float = 0.6):
    """Where on a fit canvas's viewport the bone ``parent``-``child`` lies, ``t`` along it."""
    a = canvas.joint_points[canvas.template.index(parent)]
    b = canvas.joint_points[canvas.template.index(child)]
    return canvas.mapFromScene(QPointF(*(a + t * (b - a))))

"""How long the real window blocks its GUI thread on Accept, undo, redo (target: <= 100 ms).

Usage (from the repository root)::

    QT_QPA_PLATFORM=offscreen nice python benchmarks/bench_gui_block.py [--baseline /tmp/base]

Builds a 24-megapixel photo (6000 x 4000) with 44 dark "animals", a project with 30 of
them cut out, their distances and cycle, opens it in the real ``MainWindow`` (offscreen)
and drives it as a user would: opens it, then again in a new window (the worst block,
and the seconds until no background job runs, e.g. the playback sprites), three GrabCut
cuts, each Accepted (Enter's action), then three undos and three redos (the Edit menu's
actions), then a switch to each other tab.
A 2 ms timer on the GUI thread records every gap between its ticks; the worst gap
during an action, less the timer period, is how long the GUI was frozen.

Each code tree runs in its own process (``PYTHONPATH`` = the tree); ``--baseline``
names the tree to compare with (e.g. ``git archive 14fb650 | tar -x -C /tmp/base``). Two more,
diagnostic columns (``--no-diagnostic`` drops them) run both trees with the cut panel's
snapshot overlays stubbed out (``CutOverlays.show_snapshots`` a no-op): what the rest of
the window costs once the overlays are cached (issue 13 gives that part to the cut panel).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

WIDTH, HEIGHT = 6000, 4000
COLUMNS, ROWS = 11, 4
CUT = 30
TICK_MS = 2
ACTIONS = (
    "open",
    "open → idle (s)",
    "reopen",
    "reopen → idle (s)",
    "accept",
    "undo",
    "redo",
    "show tab",
)
"""Rows of the table: worst block in ms, or (s) seconds until no background job runs."""


def _centres() -> list[tuple[int, int]]:
    cell_w, cell_h = WIDTH // COLUMNS, HEIGHT // ROWS
    return [
        (cell_w * c + cell_w // 2, cell_h * r + cell_h // 2)
        for r in range(ROWS)
        for c in range(COLUMNS)
    ]


def _ellipse(k: int) -> tuple[np.ndarray, tuple[int, int, int, int]]:
    """Animal ``k``'s mask (cropped to its bbox) and bbox: ellipses of varying aspect."""
    cx, cy = _centres()[k]
    rx, ry = 190 + 6 * (k % 7), 120 + 9 * ((k * 3) % 5)
    yy, xx = np.mgrid[-ry : ry + 1, -rx : rx + 1]
    lean = 0.25 * np.sin(k)
    mask = ((xx + lean * yy) / rx) ** 2 + (yy / ry) ** 2 <= 1.0
    return mask, (cx - rx, cy - ry, 2 * rx + 1, 2 * ry + 1)


def _photo(path: Path) -> None:
    from PIL import Image

    rng = np.random.default_rng(0)
    image = np.empty((HEIGHT, WIDTH, 3), np.uint8)
    image[...] = (190, 200, 160)
    image += rng.integers(0, 12, (HEIGHT, WIDTH, 1), dtype=np.uint8)
    for k in range(len(_centres())):
        mask, (x, y, w, h) = _ellipse(k)
        image[y : y + h, x : x + w][mask] = (60, 40, 30)
    Image.fromarray(image).save(path, quality=90)


def _project(folder: Path) -> None:
    from herdstudio.core.order import ordering
    from herdstudio.core.project.disk.io import save_project
    from herdstudio.core.project.model import Project, Snapshot, View

    photo = folder.parent / "herd.jpg"
    _photo(photo)
    project = Project(views={"side": View(id="side", image=str(photo), axis="side")})
    for k in range(CUT):
        mask, bbox = _ellipse(k)
        sid = f"s{k + 1:02d}"
        project.snapshots[sid] = Snapshot(id=sid, view="side", mask=mask, bbox=bbox)
    project.distances["side"] = ordering.compute_distances(project, "side")
    project.cycles["side"] = ordering.compute_cycle(project, "side")
    save_project(project, folder)


class Monitor:
    """Ticks every 2 ms on the GUI thread; the longest gap is the worst block."""

    def __init__(self) -> None:
        from PySide6.QtCore import QTimer

        self.timer = QTimer()
        self.timer.setInterval(TICK_MS)
        self.timer.timeout.connect(self._tick)
        self.last = 0.0
        self.worst = 0.0

    def _tick(self) -> None:
        now = time.perf_counter()
        self.worst = max(self.worst, now - self.last)
        self.last = now

    def measure(self, action, *, settle: float, busy) -> float:
        """Worst block (ms) from ``action`` until ``settle`` s passed and nothing runs."""
        from PySide6.QtCore import QTimer
        from PySide6.QtWidgets import QApplication

        self.worst, self.last = 0.0, time.perf_counter()
        self.timer.start()
        QTimer.singleShot(0, action)
        start = time.perf_counter()
        while time.perf_counter() - start < settle or (busy() and time.perf_counter() - start < 60):
            QApplication.processEvents()
            time.sleep(0.0005)
        self.timer.stop()
        return max(0.0, 1000 * self.worst - TICK_MS)


def _wait(predicate, timeout: float = 120.0) -> None:
    from PySide6.QtWidgets import QApplication

    start = time.perf_counter()
    while not predicate():
        if time.perf_counter() - start > timeout:
            raise TimeoutError("the window did not get there in time")
        QApplication.processEvents()
        time.sleep(0.002)


def run_child(repeats: int, *, stub_overlays: bool = False) -> dict[str, list[float]]:
    """Drive the window of the tree on ``PYTHONPATH``; worst block per action, in ms."""
    from PySide6.QtWidgets import QApplication

    app = QApplication.instance() or QApplication([])
    if stub_overlays:
        from herdstudio.gui.cut.overlays import CutOverlays

        CutOverlays.show_snapshots = lambda *args, **kwargs: None
    with tempfile.TemporaryDirectory(prefix="bench-gui-") as name:
        return _drive(app, Path(name), repeats)


def _drive(app: object, tmp: Path, repeats: int) -> dict[str, list[float]]:
    """Open the benchmark project in a real ``MainWindow`` and time each action."""
    from PySide6.QtCore import QSettings

    from herdstudio.gui.main_window import MainWindow
    from herdstudio.gui.recovery import RecoveryStore

    folder = tmp / "herd.herd"
    _project(folder)
    settings = QSettings(str(tmp / "settings.ini"), QSettings.Format.IniFormat)
    monitor = Monitor()
    results: dict[str, list[float]] = {"accept": [], "undo": [], "redo": [], "show tab": []}
    for name in ("open", "reopen"):  # a new window: sprites kept on disk may be used
        window = MainWindow(settings=settings, recovery=RecoveryStore(tmp / "recovery"))
        window.show_error = lambda t, m: print(f"error: {t}: {m}", file=sys.stderr)
        window.ask_save_changes = lambda: "discard"
        window.resize(1600, 1000)
        window.show()
        cut = window.panels["cut"]
        loaded: list[str] = []
        cut.image_loaded.connect(loaded.append)
        busy = lambda w=window: w.runner.is_running()  # noqa: E731
        started = time.perf_counter()
        opened = lambda w=window: w.open_project(folder)  # noqa: E731
        results[name] = [monitor.measure(opened, settle=0.5, busy=busy)]
        results[f"{name} → idle (s)"] = [time.perf_counter() - started]
        if name == "open":
            window.close()
            app.processEvents()  # type: ignore[attr-defined]
    _wait(lambda: bool(loaded))
    for k in range(CUT, CUT + repeats):
        mask, (x, y, w, h) = _ellipse(k)
        done: list[bool] = []
        cut.controller.cut_finished.connect(lambda d=done: d.append(True))
        cut.controller.start_rect("side", (x - 25, y - 25, w + 50, h + 50))
        _wait(lambda d=done: bool(d) and not busy())
        cut.controller.cut_finished.disconnect()
        accept = cut.actions_by_name["accept"]
        results["accept"].append(monitor.measure(accept.trigger, settle=0.5, busy=busy))
    assert len(window.session.project.snapshots) == CUT + repeats, "Accept did not add"
    for name in ("undo", "redo"):
        action = window.actions_by_name[name]
        for _ in range(repeats):
            results[name].append(monitor.measure(action.trigger, settle=0.5, busy=busy))
    for key in ("graph", "skeleton", "playback", "cut"):
        show = lambda k=key: window.show_panel(k)  # noqa: E731
        results["show tab"].append(monitor.measure(show, settle=0.5, busy=busy))
    window.close()
    app.processEvents()  # type: ignore[attr-defined]
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--baseline", type=Path, help="another code tree to compare with (e.g. a git archive)"
    )
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-diagnostic", action="store_true", help="skip the stubbed run")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--stub-overlays", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if not 1 <= args.repeats <= len(_centres()) - CUT:
        parser.error(f"--repeats must be 1..{len(_centres()) - CUT}")
    if args.child:
        print(json.dumps(run_child(args.repeats, stub_overlays=args.stub_overlays)))
        return
    here = Path(__file__).resolve().parent.parent
    trees = {"this tree": (here, False)}
    if args.baseline is not None and args.baseline.resolve() != here:
        if not args.baseline.is_dir():
            parser.error(f"--baseline {args.baseline}: not a folder")
        trees[f"baseline {args.baseline}"] = (args.baseline, False)
    if not args.no_diagnostic:
        trees["this tree, overlays stubbed"] = (here, True)
        if len(trees) == 3:
            trees[f"baseline {args.baseline}, overlays stubbed"] = (args.baseline, True)
    table = {}
    for label, (tree, stub) in trees.items():
        env = dict(os.environ, PYTHONPATH=str(tree), QT_QPA_PLATFORM="offscreen")
        command = [sys.executable, str(Path(__file__).resolve()), "--child"]
        command += ["--repeats", str(args.repeats)] + ["--stub-overlays"] * stub
        out = subprocess.run(command, env=env, capture_output=True, text=True, check=False)
        if out.returncode != 0:
            print(f"{label} failed:\n{out.stderr[-2000:]}", file=sys.stderr)
            continue
        table[label] = json.loads(out.stdout.strip().splitlines()[-1])
    print(
        f"# GUI-thread blocks, 24 MP photo, {CUT} snapshots ({platform.node()}, "
        f"{os.cpu_count()} cores)\n"
    )
    labels = list(table)
    print("| action | " + " | ".join(f"{lb}: worst ms (each run)" for lb in labels) + " |")
    print("|---" * (len(labels) + 1) + "|")
    for action in ACTIONS:
        cells = []
        for lb in labels:
            values = table[lb][action]
            digits = 1 if action.endswith("(s)") else 0
            listed = ", ".join(f"{v:.{digits}f}" for v in values)
            cells.append(f"**{max(values):.{digits}f}** ({listed})")
        print(f"| {action} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()

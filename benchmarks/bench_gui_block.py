"""How long the real window blocks its GUI thread on each action of issue 22's item 8.

Usage (from the repository root)::

    QT_QPA_PLATFORM=offscreen nice python benchmarks/bench_gui_block.py [--baseline /tmp/base]

Builds a 24-megapixel photo (6000 x 4000) with 44 dark "animals", a project with 30 of
them cut out, their distances and cycle, opens it in the real ``MainWindow`` (offscreen)
and drives it as a user would: opens it, then again in a new window (sprites kept may be
used), the first switch to the skeleton panel, then per repeat a rectangle → the GrabCut
cut shown, Accept (Enter's action), then the undos and redos (the Edit menu's actions),
then per repeat Delete of one snapshot (the list's action), Save (Ctrl+S's action) and
Recompute (the graph panel's button), and a switch to each other tab.
A 5 ms timer on the GUI thread records every gap between its ticks; the worst gap during
an action, less the timer period, is how long the GUI was frozen (target: <= 100 ms).
"open → usable" is the seconds until the window shows the project's snapshots and answers
within 100 ms from then on (target: <= 1 s); "→ list filled" (every thumbnail from the
photo), "→ photo shown" and "→ idle" (no job runs) follow.

Each code tree runs in its own process (``PYTHONPATH`` = the tree); ``--baseline``
names the tree to compare with (e.g. ``git archive 9afeccc | tar -x -C /tmp/base``).
``--where`` prints, per action, the GUI thread's stacks while it was blocked
(``gui_block_where``).
"""

from __future__ import annotations

import argparse
import inspect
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
TICK_MS = 5
USABLE_MS = 100
ACTIONS = (
    "open",
    "open → usable (s)",
    "open → list filled (s)",
    "open → photo shown (s)",
    "open → idle (s)",
    "reopen",
    "reopen → usable (s)",
    "reopen → idle (s)",
    "first switch to skeleton",
    "rectangle → cut shown",
    "accept",
    "undo",
    "redo",
    "delete",
    "save",
    "recompute",
    "show tab",
)
"""Rows of the table: worst block in ms, or (s) seconds from the start of the open."""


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
    """Ticks every 5 ms on the GUI thread; the longest gap is the worst block."""

    def __init__(self, where: bool = False) -> None:
        from PySide6.QtCore import QTimer

        self.timer = QTimer()
        self.timer.setInterval(TICK_MS)
        self.timer.timeout.connect(self._tick)
        self.last = 0.0
        self.worst = 0.0
        self.long_end = 0.0
        """When the last gap longer than ``USABLE_MS`` ended."""
        self.where = None
        if where:
            sys.path.insert(0, str(Path(__file__).resolve().parent))
            from gui_block_where import Where

            self.where = Where(lambda: self.last)

    def _tick(self) -> None:
        now = time.perf_counter()
        gap = now - self.last
        self.worst = max(self.worst, gap)
        if gap * 1000 > USABLE_MS + TICK_MS:
            self.long_end = now
        self.last = now

    def measure(self, label: str, action, *, busy, settle: float = 0.5, marks=None) -> float:
        """Worst block (ms) from ``action`` until ``settle`` s passed and nothing runs.

        ``marks`` maps names to predicates; the seconds until each first held are stored
        in ``self.marks`` (with "returned": the action's return, "usable" and "idle").
        """
        from PySide6.QtCore import QTimer
        from PySide6.QtWidgets import QApplication

        marks = dict(marks or {})
        self.marks: dict[str, float] = {}
        self.worst, self.long_end = 0.0, 0.0
        start = self.last = time.perf_counter()

        def run() -> None:
            action()
            self.marks["returned"] = time.perf_counter() - start

        if self.where is not None:
            self.where.label = label
        self.timer.start()
        QTimer.singleShot(0, run)
        while True:
            QApplication.processEvents()
            now = time.perf_counter()
            for name, held in list(marks.items()):
                if held():
                    self.marks[name] = now - start
                    del marks[name]
            idle = "returned" in self.marks and not busy() and not marks
            if (idle and now - start >= settle) or now - start > 120:
                break
            time.sleep(0.0005)
        self.marks["idle"] = now - start
        self.marks["usable"] = max(self.marks.get("returned", now - start), self.long_end - start)
        self.timer.stop()
        if self.where is not None:
            self.where.label = ""
        return max(0.0, 1000 * self.worst - TICK_MS)


def _wait(predicate, timeout: float = 120.0) -> None:
    from PySide6.QtWidgets import QApplication

    start = time.perf_counter()
    while not predicate():
        if time.perf_counter() - start > timeout:
            raise TimeoutError("the window did not get there in time")
        QApplication.processEvents()
        time.sleep(0.002)


def run_child(repeats: int, where: bool = False) -> dict[str, list[float]]:
    """Drive the window of the tree on ``PYTHONPATH``; worst block per action, in ms."""
    from PySide6.QtWidgets import QApplication

    app = QApplication.instance() or QApplication([])
    with tempfile.TemporaryDirectory(prefix="bench-gui-") as name:
        os.environ["HERDSTUDIO_CACHE_DIR"] = str(Path(name) / "cache")
        monitor = Monitor(where)
        results = _drive(app, Path(name), repeats, monitor)
        if monitor.where is not None:
            monitor.where.stop()
            print(monitor.where.report(), file=sys.stderr)
        return results


def _window(tmp: Path):
    from PySide6.QtCore import QSettings

    from herdstudio.gui.main_window import MainWindow
    from herdstudio.gui.recovery import RecoveryStore

    settings = QSettings(str(tmp / "settings.ini"), QSettings.Format.IniFormat)
    window = MainWindow(settings=settings, recovery=RecoveryStore(tmp / "recovery"))
    window.show_error = lambda t, m: print(f"error: {t}: {m}", file=sys.stderr)
    window.ask_save_changes = lambda: "discard"
    window.resize(1600, 1000)
    window.show()
    return window


def _filled(snapshots) -> bool:
    """Every item of the list complete: flags and thumbnails from the photo, not silhouettes."""
    return snapshots.list.count() == CUT and getattr(snapshots, "is_filled", True)


def _open(app, tmp: Path, folder: Path, monitor: Monitor, results: dict) -> object:
    """Open the project twice (as File > Open does), each in a new window; the second stays."""
    for name in ("open", "reopen"):
        window = _window(tmp)
        cut = window.panels["cut"]
        loaded: list[str] = []
        cut.image_loaded.connect(loaded.append)
        busy = lambda w=window: w.runner.is_running()  # noqa: E731
        background = "background" in inspect.signature(window.open_project).parameters
        kwargs = {"background": True} if background else {}
        opened = lambda w=window, k=kwargs: w.open_project(folder, **k)  # noqa: E731
        marks = {
            "listed": lambda c=cut: c.snapshots.list.count() == CUT,
            "list": lambda c=cut: _filled(c.snapshots),
            "photo": lambda d=loaded: bool(d),
        }
        results[name] = [monitor.measure(name, opened, busy=busy, marks=marks)]
        usable = max(monitor.marks["usable"], monitor.marks.get("listed", -1))
        results.setdefault(f"{name} → usable (s)", []).append(usable)
        for mark, row in (("list", "list filled"), ("photo", "photo shown")):
            results.setdefault(f"{name} → {row} (s)", []).append(monitor.marks.get(mark, -1))
        results[f"{name} → idle (s)"] = [monitor.marks["idle"]]
        if name == "open":
            window.close()
            app.processEvents()
    return window


def _drive(app, tmp: Path, repeats: int, monitor: Monitor) -> dict[str, list[float]]:
    """Open the benchmark project in a real ``MainWindow`` and time each action."""
    folder = tmp / "herd.herd"
    _project(folder)
    results: dict[str, list[float]] = {}
    window = _open(app, tmp, folder, monitor, results)
    busy = lambda: window.runner.is_running()  # noqa: E731
    cut = window.panels["cut"]
    _wait(lambda: cut.image is not None)

    def record(row: str, action, **kwargs) -> None:
        results.setdefault(row, []).append(monitor.measure(row, action, busy=busy, **kwargs))

    record("first switch to skeleton", lambda: window.show_panel("skeleton"))
    record("show tab", lambda: window.show_panel("cut"))
    for k in range(CUT, CUT + repeats):
        mask, (x, y, w, h) = _ellipse(k)
        done: list[bool] = []
        cut.controller.cut_finished.connect(lambda d=done: d.append(True))
        rect = (x - 25, y - 25, w + 50, h + 50)
        record(
            "rectangle → cut shown",
            lambda r=rect: cut.controller.start_rect("side", r),
            marks={"cut": lambda d=done: bool(d)},
        )
        cut.controller.cut_finished.disconnect()
        record("accept", cut.actions_by_name["accept"].trigger)
    assert len(window.session.project.snapshots) == CUT + repeats, "Accept did not add"
    for name in ("undo", "redo"):
        for _ in range(repeats):
            record(name, window.actions_by_name[name].trigger)
    for k in range(repeats):
        window.show_panel("cut")
        cut.snapshots.select(f"s{k + 1:02d}")
        record("delete", cut.snapshots.actions_by_name["delete"].trigger)
        stack = window.session.undo_stack
        record("save", window.actions_by_name["save"].trigger, marks={"clean": stack.isClean})
        assert stack.isClean(), "Save did not save"
        record("show tab", lambda: window.show_panel("graph"))
        record("recompute", window.panels["graph"].recompute_button.click)
    for key in ("skeleton", "playback", "cut"):
        record("show tab", lambda k=key: window.show_panel(k))
    window.close()
    app.processEvents()
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--baseline", type=Path, help="another code tree to compare with (e.g. a git archive)"
    )
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--where", action="store_true", help="print where the GUI blocked")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if not 1 <= args.repeats <= len(_centres()) - CUT:
        parser.error(f"--repeats must be 1..{len(_centres()) - CUT}")
    if args.child:
        print(json.dumps(run_child(args.repeats, args.where)))
        return
    here = Path(__file__).resolve().parent.parent
    trees = {"this tree": here}
    if args.baseline is not None and args.baseline.resolve() != here:
        if not args.baseline.is_dir():
            parser.error(f"--baseline {args.baseline}: not a folder")
        trees[f"baseline {args.baseline}"] = args.baseline
    table = {}
    for label, tree in trees.items():
        env = dict(os.environ, PYTHONPATH=str(tree), QT_QPA_PLATFORM="offscreen")
        command = [sys.executable, str(Path(__file__).resolve()), "--child"]
        command += ["--repeats", str(args.repeats)] + ["--where"] * args.where
        out = subprocess.run(command, env=env, capture_output=True, text=True, check=False)
        if args.where:
            print(f"# where {label} blocked\n{out.stderr}", file=sys.stderr)
        if out.returncode != 0:
            print(f"{label} failed:\n{out.stderr[-2000:]}", file=sys.stderr)
            continue
        table[label] = json.loads(out.stdout.strip().splitlines()[-1])
    _print_table(table)


def _print_table(table: dict[str, dict[str, list[float]]]) -> None:
    print(
        f"# GUI-thread blocks, 24 MP photo, {CUT} snapshots ({platform.node()}, "
        f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f})\n"
    )
    labels = list(table)
    print("| action | " + " | ".join(f"{lb}: worst (each run)" for lb in labels) + " |")
    print("|---" * (len(labels) + 1) + "|")
    for action in ACTIONS:
        cells = []
        for lb in labels:
            values = table[lb].get(action, [])
            digits = 2 if action.endswith("(s)") else 0
            listed = ", ".join(f"{v:.{digits}f}" for v in values)
            cells.append(f"**{max(values):.{digits}f}** ({listed})" if values else "—")
        print(f"| {action} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()

"""Speed of cutting on 24 MP photos and of the joint cut, against a baseline tree.

Usage (from the repository root)::

    nice python benchmarks/bench_herd_cut_speed.py [--baseline-tree /tmp/base-cut]
        [--repeats 3] [--rounds 2] [--section speed accept]

``speed``: each tree (this one, and the baseline's ``herdstudio`` when given) runs the
cases below in a child process (``--child``, its tree first on PYTHONPATH), the trees
alternating for ``--rounds`` rounds; per case the median of ``--repeats`` wall-clock
seconds and of CPU seconds (``time.process_time``, both threads counted) of the best
round. The photos: COCO val 5992 (five sheep) upscaled to 6000x4000 (24 MP), and the
synthetic cow-and-calf of tests/factories/herd_synth.py upscaled to 6000x3692.

- ``first``: ``herd_cut`` of the leftmost sheep, nothing accepted yet (plain GrabCut).
- ``second``: ``herd_cut`` of the next sheep with the first accepted (herd-aware).
- ``refine``: one drag stroke (bench_herd_cut_data.drag_stroke) refining ``second``.
- ``retake``: ``together.cut_one`` of the calf after the cow's cut took it (the
  plausibility retry: the cut as if the cow were not cut, then the joint cut).
- ``joint12``: ``joint.joint_cut`` of the synthetic 12-animal herd
  (tests/factories/herd_synth.py, 1040x160, the working size) from its herd cuts.
- ``cut_all12``: ``together.cut_all`` of that herd (twelve herd cuts, then the joint cut).
- ``snap_stroke`` (GUI thread) and ``snap_lasso`` (6 clicks, a worker) on the 24 MP pair.

``accept``: the GUI-thread time of each Accept in the real cut panel (offscreen) on a
24 MP photo filling up with 30 snapshots (this tree only).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
CASES = (
    "first",
    "second",
    "refine",
    "retake",
    "joint12",
    "cut_all12",
    "snap_stroke",
    "snap_lasso",
)


def _timed(fn, repeats: int) -> tuple[float, float]:
    walls, cpus = [], []
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    return float(np.median(walls)), float(np.median(cpus))


def _pair():
    """The cow-and-calf photo and rectangles, from either tree's tests."""
    sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "tests" / "core")]
    try:
        from factories.herd_synth import CALF_RECT, LEFT_RECT, two_touching
    except ImportError:  # the baseline tree kept them in the joint cut's tests
        from test_joint_cut import CALF_RECT, LEFT_RECT, two_touching
    return two_touching()[0], LEFT_RECT, CALF_RECT


def _cases(repeats: int) -> dict[str, tuple[float, float]]:
    """Every case's (wall, CPU) median seconds, with the tree on ``sys.path``."""
    small, left, calf = _pair()  # puts the tests on the path first
    from bench_herd_cut_data import drag_stroke, load_photo
    from factories.herd_synth import herd_photo

    from herdstudio.core.cut import herd, joint, together
    from herdstudio.core.cut.snapping import snap_lasso, snap_stroke
    from herdstudio.core.cut.strokes import Stroke

    photo, animals = load_photo(5992)
    fx, fy = 6000 / photo.shape[1], 4000 / photo.shape[0]
    big = cv2.resize(photo, (6000, 4000), interpolation=cv2.INTER_LINEAR)

    def up(rect, sx=fx, sy=fy):
        return (round(rect[0] * sx), round(rect[1] * sy), round(rect[2] * sx), round(rect[3] * sy))

    (r1, _), (r2, t2) = animals[0], animals[1]
    truth2 = cv2.resize(t2.astype(np.uint8), (6000, 4000), interpolation=cv2.INTER_NEAREST) > 0
    first = herd.herd_cut(big, up(r1))
    members = [herd.Member(first.mask, first.bbox)]
    second = herd.herd_cut(big, up(r2), members=members)
    stroke = drag_stroke(second.full_mask(), truth2)
    pair = cv2.resize(small, (6000, 3692), interpolation=cv2.INTER_LINEAR)
    px, py = 6000 / small.shape[1], 3692 / small.shape[0]
    cow = herd.herd_cut(pair, up(left, px, py))
    taken = [herd.Member(cow.mask, cow.bbox)]
    herd_image, herd_animals = herd_photo(np.random.default_rng(0), count=12)
    rects = [a[0] for a in herd_animals]
    starts = together.cut_all(herd_image, rects).animals
    brush = Stroke(np.array([[150.0 * px, 80.0 * py], [160.0 * px, 85.0 * py]]), 40.0, "fg")
    angles = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    clicks = np.stack([(175 + 40 * np.cos(angles)) * px, (90 + 30 * np.sin(angles)) * py], 1)
    runs = {
        "first": lambda: herd.herd_cut(big, up(r1)),
        "second": lambda: herd.herd_cut(big, up(r2), members=members),
        "refine": lambda: herd.herd_cut(
            big, up(r2), members=members, strokes=[stroke], previous=second
        ),
        "retake": lambda: together.cut_one(pair, up(calf, px, py), members=taken, free=[0]),
        "joint12": lambda: joint.joint_cut(herd_image, rects, start=starts, iterations=2),
        "cut_all12": lambda: together.cut_all(herd_image, rects),
        "snap_stroke": lambda: snap_stroke(pair, brush),
        "snap_lasso": lambda: snap_lasso(pair, clicks),
    }
    return {name: _timed(runs[name], repeats) for name in CASES}


def _child(tree: Path, repeats: int) -> dict[str, tuple[float, float]]:
    """The cases run in a child process with ``tree`` first on PYTHONPATH."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tree), str(HERE)]))
    command = [sys.executable, str(Path(__file__)), "--child", "--repeats", str(repeats)]
    out = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def section_speed(baseline: Path | None, repeats: int, rounds: int) -> None:
    trees = {"this tree": ROOT} | ({"baseline": baseline} if baseline else {})
    best: dict[str, dict[str, tuple[float, float]]] = {}
    for _ in range(rounds):
        for label, tree in trees.items():
            got = _child(tree, repeats)
            known = best.setdefault(label, got)
            for case, value in got.items():
                if value[0] < known[case][0]:
                    known[case] = value
    print(f"## Speed (median of {repeats}, best of {rounds} rounds; wall s / CPU s)\n")
    print("| case | " + " | ".join(trees) + " |")
    print("|---|" + "---|" * len(trees))
    for case in CASES:
        cells = [f"{best[t][case][0]:.3f} / {best[t][case][1]:.3f}" for t in trees]
        print(f"| {case} | " + " | ".join(cells) + " |")
    print()


def section_accept(count: int = 30, side: int = 6000) -> None:
    """GUI-thread time of each Accept in the real cut panel (offscreen), on a 24 MP photo
    whose view fills with ``count`` snapshots: the draft is set directly (GrabCut runs in
    a worker anyway), then Accept is timed up to the panel's redraw."""
    import os
    import tempfile

    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from PIL import Image
    from PySide6.QtWidgets import QApplication

    from herdstudio.core.project.model import Project, View
    from herdstudio.gui.cut.draft import Draft
    from herdstudio.gui.cut.panel import CutPanel
    from herdstudio.gui.session import Session
    from herdstudio.gui.workers import JobRunner

    app = QApplication.instance() or QApplication([])
    height = side * 2 // 3
    rng = np.random.default_rng(0)
    photo = rng.integers(0, 255, (height // 8, side // 8, 3), np.uint8)
    photo = cv2.resize(photo, (side, height), interpolation=cv2.INTER_NEAREST)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "big.png"
        Image.fromarray(photo).save(path)
        session = Session(Project(views={"side": View(id="side", image=str(path))}))
        runner = JobRunner()
        panel = CutPanel(session, runner)
        panel.resize(1280, 800)
        panel.show()
        while panel.image is None:
            app.processEvents()
            time.sleep(0.01)
        times = []
        cols, w, h = 6, side // 6, height // 5
        for i in range(count):
            x, y = (i % cols) * w, (i // cols) * h
            mask = np.zeros((h - 20, w - 20), bool)
            cv2.ellipse(
                mask.view(np.uint8), (w // 2 - 10, h // 2 - 10), (w // 3, h // 3), 0, 0, 360, 1, -1
            )
            panel.controller.drafts.draft = Draft(
                view="side", mask=mask, bbox=(x + 10, y + 10, w - 20, h - 20)
            )
            app.processEvents()
            start = time.perf_counter()
            panel.accept()
            app.processEvents()
            times.append(time.perf_counter() - start)
        runner.wait(5000)
        panel.close()
    print(f"## Accept in the cut panel, {side}x{height} photo ({side * height / 1e6:.0f} MP)\n")
    print("| snapshots | Accept (GUI thread), median ms | worst ms |")
    print("|---|---|---|")
    for lo, hi in ((0, 10), (10, 20), (20, count))[: math.ceil(count / 10)]:
        part = times[lo:hi]
        print(f"| {lo + 1}-{hi} | {1000 * np.median(part):.0f} | {1000 * max(part):.0f} |")
    print()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--section", nargs="+", default=["speed"])
    parser.add_argument("--baseline-tree", type=Path)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(_cases(args.repeats)))
        return 0
    print(f"machine: {platform.machine()}, {platform.python_version()}, 2 cores shared\n")
    if "speed" in args.section:
        section_speed(args.baseline_tree, args.repeats, args.rounds)
    if "accept" in args.section:
        section_accept()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Cost of per-frame holds: the playback's frame lookup and a full export, base vs this tree.

The playback model became a cumulative timeline (a bisect per view per frame) so that
frames can be held; this measures what that costs where it runs most: ``frame_at`` (the
GUI panel asks it every 15 ms tick, the GIF/APNG previews at every change) and a whole
export of the timed formats. Each tree runs in its own process (``PYTHONPATH``); the
base is the tree before the holds (make it with ``git archive 9afeccc``). "this tree,
held" holds every third frame of both views 2 steps.

    python benchmarks/bench_playback_holds.py --base /tmp/base-play [--calls 20000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
FORMATS = "sheet gif apng player godot poses"


def child(calls: int, repeat: int, held: bool) -> dict[str, float]:
    """Time ``frame_at`` and an export in this process's tree."""
    sys.path.insert(0, str(REPO / "tests"))
    from factories.export_synth import synthetic_project

    from herdstudio.core.animate.playback import Playback
    from herdstudio.core.export.folder import export_project

    work = Path(tempfile.mkdtemp(prefix="bench-holds-"))
    project = synthetic_project(work / "p", views=(("side", 16, "full"), ("top", 12, "half")))
    if held:
        for view in project.cycles.values():
            for sid in view.order[::3]:
                project.holds[sid] = 2.0
    playback = Playback.from_project(project, inbetween="dissolve")
    times = [k * 0.0137 for k in range(calls)]
    lookups = []
    for _ in range(repeat):
        start = time.perf_counter()
        for t in times:
            playback.frame_at(t)
        lookups.append((time.perf_counter() - start) / calls * 1e6)
    exports = []
    for k in range(repeat):
        start = time.perf_counter()
        export_project(project, work / f"out{k}", formats=FORMATS)
        exports.append(time.perf_counter() - start)
    return {"frame_at_us": min(lookups), "export_s": min(exports)}


def run(tree: Path, args: argparse.Namespace, held: bool) -> dict[str, float]:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    command = [sys.executable, __file__, "--child", "--calls", str(args.calls)]
    command += ["--repeat", str(args.repeat)] + (["--held"] if held else [])
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", type=Path, help="the tree before the holds")
    parser.add_argument("--calls", type=int, default=20000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--held", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(child(args.calls, args.repeat, args.held)))
        return
    rows = []
    if args.base is not None:
        rows.append(("base (before holds)", run(args.base, args, held=False)))
    rows.append(("this tree, no holds", run(REPO, args, held=False)))
    rows.append(("this tree, held", run(REPO, args, held=True)))
    print("two views (16 full + 12 half frames), dissolve; best of", args.repeat)
    print(f"{'tree':<22} {'frame_at (us)':>14} {'export (s)':>11}")
    for name, row in rows:
        print(f"{name:<22} {row['frame_at_us']:>14.1f} {row['export_s']:>11.2f}")


if __name__ == "__main__":
    main()

"""A save killed (SIGKILL) at any moment leaves a project that loads as the old or new state.

A helper process imports herdstudio once and forks one saver per kill, so that each of
the many kills costs milliseconds rather than a fresh interpreter start.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from factories.project_samples import project_state, sample_project, write_photos

from herdstudio.core.project.disk.atomic import TEMP_PREFIX
from herdstudio.core.project.disk.io import load_project, save_project

SNAPSHOTS = 8
KILLS = 40

FORKER = textwrap.dedent(
    """
    import os, sys
    import os
    sys.path[:0] = [sys.argv[1], os.path.dirname(sys.argv[1])]
    from pathlib import Path
    from factories.project_samples import sample_project
    from herdstudio.core.project.disk.io import save_project

    photos, folder, n = [Path(p) for p in sys.argv[2:4]], Path(sys.argv[4]), int(sys.argv[5])
    save_project(sample_project(photos, snapshots=n), Path(sys.argv[6]))  # warm up imports
    print("ready", flush=True)
    for line in sys.stdin:
        command, *args = line.split()
        if command == "go":
            pid = os.fork()
            if pid == 0:  # the saver: new state, old state, new state... until killed
                states = [sample_project(photos, variant=v, snapshots=n) for v in (1, 0)]
                k = 0
                while True:
                    save_project(states[k % 2], folder)
                    k += 1
            print(pid, flush=True)
        elif command == "reap":
            os.waitpid(int(args[0]), 0)
            print("reaped", flush=True)
    """
)


class Forker:
    """The helper process: ``start()`` forks a saver and returns its pid."""

    def __init__(self, photos: list[Path], folder: Path, scratch: Path):
        args = [str(Path(__file__).parent), *map(str, photos), str(folder), str(SNAPSHOTS)]
        self.process = subprocess.Popen(
            [sys.executable, "-c", FORKER, *args, str(scratch)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        assert self._ask(None) == "ready"

    def _ask(self, line: str | None) -> str:
        if line is not None:
            self.process.stdin.write(line + "\n")
            self.process.stdin.flush()
        return self.process.stdout.readline().strip()

    def start(self) -> int:
        return int(self._ask("go"))

    def kill(self, pid: int) -> None:
        os.kill(pid, signal.SIGKILL)
        assert self._ask(f"reap {pid}") == "reaped"

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait(timeout=10)
        self.process.stdout.close()


def median_save_time(projects, folder: Path) -> float:
    """How long one save takes here, once the imports are warm."""
    times = []
    for k in range(5):
        started = time.perf_counter()
        save_project(projects[k % 2], folder)
        times.append(time.perf_counter() - started)
    return float(np.median(times))


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs POSIX fork and SIGKILL")
def test_sigkill_during_save_leaves_old_or_new_state(tmp_path):
    photos = write_photos(tmp_path / "photos")
    folder = tmp_path / "gallop.herd"
    old = sample_project(photos, variant=0, snapshots=SNAPSHOTS)
    new = sample_project(photos, variant=1, snapshots=SNAPSHOTS)
    save_project(old, folder)
    save_time = median_save_time([new, old], tmp_path / "timing.herd")
    states = {"old": project_state(old), "new": project_state(new)}

    rng = np.random.default_rng(2024)
    forker = Forker(photos, folder, tmp_path / "warm-up.herd")
    seen, mid_save = [], 0
    try:
        for _ in range(KILLS):
            pid = forker.start()
            time.sleep(rng.uniform(0, 3 * save_time))  # over the first few saves
            forker.kill(pid)
            state = project_state(load_project(folder))
            mid_save += any(p.name.startswith(TEMP_PREFIX) for p in folder.rglob("*"))
            matches = [name for name, expected in states.items() if state == expected]
            assert matches, f"after kill {len(seen) + 1} the project is neither old nor new"
            seen.append(matches[0])
    finally:
        forker.close()
    assert set(seen) == {"old", "new"}, seen  # kills landed before and after the rename
    assert mid_save > 0  # and some while a file was half written

    # a normal save afterwards leaves exactly the files the project refers to
    project = load_project(folder)
    save_project(project)
    masks = [p for p in (folder / "masks").iterdir() if p.suffix == ".png"]
    assert len(masks) == len(project.snapshots)

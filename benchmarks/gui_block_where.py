"""Where the GUI thread is while it blocks: a sampler thread for ``bench_gui_block --where``.

Every 2 ms, while the heartbeat is more than ``LATE_S`` late, it reads the GUI thread's
stack (``sys._current_frames``) and counts its innermost herdstudio frames. A diagnostic
only: the table's numbers never come from it.
"""

from __future__ import annotations

import sys
import threading
import time
from collections import Counter
from collections.abc import Callable

LATE_S = 0.03
SAMPLE_S = 0.002
DEPTH = 8


class Where:
    """Counts the GUI thread's herdstudio stacks while ``last_tick()`` is late."""

    def __init__(self, last_tick: Callable[[], float]) -> None:
        self._last_tick = last_tick
        self._main = threading.main_thread().ident
        self.label = ""
        self.counts: dict[str, Counter[str]] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(SAMPLE_S):
            if not self.label or time.perf_counter() - self._last_tick() < LATE_S:
                continue
            frame = sys._current_frames().get(self._main)
            stack = []
            while frame is not None and len(stack) < DEPTH:
                name = frame.f_code.co_filename
                if "herdstudio" in name or not stack:
                    short = name.rsplit("herdstudio/", 1)[-1]
                    stack.append(f"{short}:{frame.f_lineno} {frame.f_code.co_name}")
                frame = frame.f_back
            self.counts.setdefault(self.label, Counter())[" < ".join(stack)] += 1

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()

    def report(self, top: int = 6) -> str:
        """The most sampled stacks per action, in ms of blocked GUI thread."""
        lines = []
        for label, counter in self.counts.items():
            lines.append(f"## {label}")
            for stack, n in counter.most_common(top):
                lines.append(f"  {n * SAMPLE_S * 1000:6.0f} ms  {stack}")
        return "\n".join(lines)

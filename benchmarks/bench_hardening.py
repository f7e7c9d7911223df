"""Hardening targets of issue 14: projects lost to concurrent savers, export safety.

Usage (from the repository root)::

    nice python benchmarks/bench_hardening.py [--rounds 100] [--kills 20]

1. Two processes save one project ``--rounds`` times each (their masks differ, so each
   save removes the files the other's project.json named) while this process loads it
   in a loop. A project is *lost* when a load fails. Baseline in the same run: the
   same race with the lock and the reload-on-change switched off (herdstudio before).
2. Export ownership: a user's own player.html and frames/side_00.png in OUT, a
   symlinked OUT/frames, a manifest entry that is a symlink: files overwritten or
   deleted that herdstudio did not write.
3. ``herdstudio export`` SIGKILLed at random moments ``--kills`` times: temporary
   folders left after the next export.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT / "tests" / "core"), str(ROOT / "tests"), str(ROOT)]

from saver_race import race  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=100)
    parser.add_argument("--kills", type=int, default=20)
    args = parser.parse_args()
    print("## Two concurrent savers and a reader\n")
    print(
        "| variant | rounds | saves | refused | failed loads (savers) | failed loads "
        "(reader, of loads) | final project loads | seconds |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name, unlocked in (("baseline: no lock, no reload", True), ("herdstudio (lock)", False)):
        with tempfile.TemporaryDirectory() as scratch:
            r = race(Path(scratch), args.rounds, unlocked=unlocked)
        print(
            f"| {name} | {r['rounds']} | {r['saves']} | {r['refused']} | "
            f"{r['saver_load_failures']} | {r['reader_load_failures']} of {r['reader_loads']} | "
            f"{'yes' if r['final_loads'] else 'NO'} | {r['seconds']:.1f} |"
        )
    try:
        from export_hazards import export_table
    except ImportError:
        return
    print()
    export_table(kills=args.kills)


if __name__ == "__main__":
    main()

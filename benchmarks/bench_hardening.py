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
4. With ``--hostile``: every case of tests/hostile/ run as a real
   ``herdstudio`` process (timeout ``--timeout`` s), on this tree and on the baseline
   commit (``git archive``): tracebacks, hangs, exit codes other than 2, multi-line errors.
5. With ``--info N [N ...]`` alone: ``herdstudio info`` on a project of N snapshots that
   all name one small mask (issue 23: quadratic in N before), wall time and peak RSS, on
   this tree and on ``--info-baseline`` (default: commit 7b3400f, before issue 23), each
   run stopped after ``--info-timeout`` s.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import subprocess
import sys
import tempfile
import time
import types
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT / "tests" / "core"), str(ROOT / "tests"), str(ROOT)]

from saver_race import race  # noqa: E402

BASELINE = "14fb650"
"""The commit before this hardening: its export module is the export baseline."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=100)
    parser.add_argument("--kills", type=int, default=20)
    parser.add_argument("--hostile", action="store_true", help="also run the hostile suite")
    parser.add_argument("--hostile-only", action="store_true", help="only the hostile suite")
    parser.add_argument("--hostile-baseline", default=BASELINE, metavar="COMMIT")
    parser.add_argument("--timeout", type=float, default=20.0)
    parser.add_argument("--info", type=int, nargs="+", metavar="N", help="only the info table")
    parser.add_argument("--info-baseline", default="7b3400f")
    parser.add_argument("--info-timeout", type=float, default=400.0)
    args = parser.parse_args()
    if args.info:
        info_table(args.info, args.info_baseline, args.info_timeout)
        return
    if args.hostile_only:
        hostile_table(args.timeout, args.hostile_baseline)
        return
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
    print()
    export_table(kills=args.kills)
    if args.hostile:
        print()
        hostile_table(args.timeout, args.hostile_baseline)


def hostile_table(timeout: float, commit: str = BASELINE) -> None:
    """Outcomes of the hostile suite's cases as real processes, baseline against this tree."""
    from factories.hostile import build_pristine, make_scene

    cases = hostile_cases()
    with tempfile.TemporaryDirectory() as scratch:
        baseline = Path(scratch) / "baseline"
        baseline.mkdir()
        archive = subprocess.run(["git", "archive", commit], cwd=ROOT, capture_output=True)
        subprocess.run(["tar", "-x", "-C", str(baseline)], input=archive.stdout, check=True)
        pristine = Path(scratch) / "pristine"
        pristine.mkdir()
        build_pristine(pristine)
        print(f"## Hostile suite as processes ({len(cases)} cases, timeout {timeout:g} s)\n")
        print("| tree | tracebacks | hangs | exit code not 2 | more than one line | all good |")
        print("|---|---|---|---|---|---|")
        for name, tree in ((f"baseline ({commit})", baseline), ("herdstudio", ROOT)):
            counts = dict.fromkeys(("traceback", "hang", "code", "lines", "good"), 0)
            for k, (case, (setup, _)) in enumerate(cases.items()):
                if tree == baseline and case in BASELINE_SKIP:
                    continue
                folder = Path(scratch) / f"{name[:4]}{k}"
                folder.mkdir()
                scene = make_scene(pristine, folder)
                outcome = _run_case(setup(scene), tree, timeout)
                for key in outcome:
                    counts[key] += 1
            print(
                f"| {name} | {counts['traceback']} | {counts['hang']} | {counts['code']} | "
                f"{counts['lines']} | {counts['good']} |"
            )
        print(f"\nNot run on the baseline: {', '.join(BASELINE_SKIP)}.")


BASELINE_SKIP = (
    "sparse 4 GB project.json",
    "coco polygon with NaN",
    "coco polygon with Infinity",
    "coco polygon at 1e308",
    "coco polygon at -1e308",
    "coco polygon at 1e12",
    "coco RLE 100000x100000",
    "coco 3000 polygons",
    "coco file /dev/zero",
    "coco sparse 1 GB file",
    "import a FIFO COCO file",
    "export --scale 64 that would not fit in memory",
    "export --min-height 16384 that would not fit",
)
"""Cases not run on the baseline: memory bombs there (4 GB read, pycocotools asking for
tens of GB, OpenCV's resize), and a FIFO it would wait on until the timeout."""


def hostile_cases() -> dict:
    """Every case of the hostile suite's modules (tests/hostile/), by name."""
    import importlib

    sys.path.insert(0, str(ROOT / "tests" / "hostile"))
    cases: dict = {}
    for name in ("files", "arguments", "outputs", "coco", "processes"):
        module = importlib.import_module(f"test_hostile_{name}")
        cases.update(getattr(module, "cases", {}))
        cases.update(getattr(module, "PROCESS_CASES", {}))
    return cases


def _run_case(argv: list, tree: Path, timeout: float) -> list[str]:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    try:
        done = subprocess.run(
            [sys.executable, "-m", "herdstudio", *map(str, argv)],
            capture_output=True,
            text=True,
            errors="replace",
            timeout=timeout,
            env=env,
            cwd=tree,
        )
    except subprocess.TimeoutExpired:
        return ["hang"]
    outcome = []
    if "Traceback" in done.stderr:
        outcome.append("traceback")
    if done.returncode != 2:
        outcome.append("code")
    if done.stderr.count("\n") != 1:
        outcome.append("lines")
    return outcome or ["good"]


def baseline_export_module():
    """The export module of commit 14fb650 (before ownership checks), loaded from git."""
    source = subprocess.run(
        ["git", "show", f"{BASELINE}:herdstudio/core/export/folder.py"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    module = types.ModuleType("baseline_export_folder")
    sys.modules[module.__name__] = module  # dataclasses look their module up
    exec(compile(source, "baseline folder.py", "exec"), module.__dict__)  # noqa: S102
    return module


def hazards(export, root: Path) -> tuple[int, int]:
    """(foreign files overwritten or deleted, files written outside OUT) over 4 scenes."""
    from dataclasses import replace

    from factories.export_synth import synthetic_project

    project = synthetic_project(root / "photos", views=(("side", 5, "half"),))
    damaged = written_outside = 0

    def attempt(out: Path, p=project) -> None:
        with contextlib.suppress(Exception):  # a refusal is the safe outcome
            export(p, out)

    for k, mine in enumerate(("player.html", "frames/side_00.png")):
        out = root / f"own{k}"
        (out / mine).parent.mkdir(parents=True)
        (out / mine).write_bytes(b"mine")
        attempt(out)
        damaged += (out / mine).read_bytes() != b"mine"
    out, elsewhere = root / "linked", root / "elsewhere"
    out.mkdir()
    elsewhere.mkdir()
    (out / "frames").symlink_to(elsewhere)
    attempt(out)
    written_outside += len(list(elsewhere.iterdir()))
    out, precious = root / "entry", root / "precious.png"
    attempt(out)
    precious.write_bytes(b"keep")
    (out / "frames" / "side_04.png").unlink()
    (out / "frames" / "side_04.png").symlink_to(precious)
    cycle = project.cycles["side"]
    attempt(out, replace(project, cycles={"side": replace(cycle, order=cycle.order[:3])}))
    damaged += not precious.exists()
    return damaged, written_outside


def killed_exports(export, root: Path, kills: int) -> tuple[int, int]:
    """(kills that left a temp folder, temp folders in OUT after the last export)."""
    from factories.export_synth import synthetic_project

    project = synthetic_project(root / "photos", views=(("side", 5, "half"),))
    out = root / "out"
    started = time.perf_counter()
    export(project, out)
    seconds = time.perf_counter() - started
    rng = np.random.default_rng(14)
    after_kill = 0
    for _ in range(kills):
        pid = os.fork()
        if pid == 0:
            while True:
                export(project, out)
        time.sleep(rng.uniform(0, 2 * seconds))
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        after_kill += any(p.name.startswith(".herdtmp") for p in out.iterdir())
        export(project, out)
    left = sum(p.name.startswith(".herdtmp") for p in out.iterdir())
    return after_kill, left


def export_table(kills: int) -> None:
    from herdstudio.core.export import folder

    print("## Export safety\n")
    print(
        "| variant | user files overwritten/deleted (of 3) | files written outside OUT | "
        f"kills leaving a temp folder (of {kills}) | temp folders in OUT after the last export |"
    )
    print("|---|---|---|---|---|")
    for name, module in (
        (f"baseline ({BASELINE})", baseline_export_module()),
        ("herdstudio", folder),
    ):
        with tempfile.TemporaryDirectory() as scratch:
            damaged, outside = hazards(module.export_project, Path(scratch))
        with tempfile.TemporaryDirectory() as scratch:
            left, remaining = killed_exports(module.export_project, Path(scratch), kills)
        print(f"| {name} | {damaged} | {outside} | {left} | {remaining} |")


def many_snapshot_project(root: Path, count: int) -> Path:
    """A saved project whose ``count`` snapshots all name the one 3 KB mask of the first."""
    import json

    from factories.project_samples import sample_project, write_photos

    from herdstudio.core.project.disk.io import save_project

    folder = root / f"n{count}.herd"
    save_project(sample_project(write_photos(root / "photos")), folder)
    document = json.loads((folder / "project.json").read_text())
    first = next(s for s in document["snapshots"] if s["view"] == "side")
    document["snapshots"] = [{**first, "id": f"m{i:06d}", "name": ""} for i in range(count)]
    document["constraints"] = {}
    document["results"] = {"cycles": {}, "distances": {}, "fits": {}, "headings": {}, "link": None}
    (folder / "project.json").write_text(json.dumps(document))
    return folder


def _timed_process(argv: list, tree: Path, timeout: float) -> tuple[float | None, float, int]:
    """(seconds or None on timeout, peak RSS in MB, exit code) of a herdstudio process."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    started = time.perf_counter()
    child = subprocess.Popen(
        [sys.executable, "-m", "herdstudio", *map(str, argv)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env=env,
        cwd=tree,
    )
    deadline = started + timeout
    while True:
        pid, status, usage = os.wait4(child.pid, os.WNOHANG)
        if pid:
            break
        if time.perf_counter() > deadline:
            child.kill()
            _, status, usage = os.wait4(child.pid, 0)
            return None, usage.ru_maxrss / 1024, -9
        time.sleep(0.05)
    seconds = time.perf_counter() - started
    return seconds, usage.ru_maxrss / 1024, os.waitstatus_to_exitcode(status)


def info_table(counts: list[int], baseline_commit: str, timeout: float) -> None:
    """``herdstudio info`` on N snapshots naming one mask: this tree against the baseline."""
    with tempfile.TemporaryDirectory() as scratch:
        baseline = Path(scratch) / "baseline"
        baseline.mkdir()
        archive = subprocess.run(
            ["git", "archive", baseline_commit], cwd=ROOT, capture_output=True, check=True
        )
        subprocess.run(["tar", "-x", "-C", str(baseline)], input=archive.stdout, check=True)
        print(f"## `herdstudio info` on N snapshots naming one mask (timeout {timeout:g} s)\n")
        print("| N | tree | seconds | peak RSS MB | exit |")
        print("|---|---|---|---|---|")
        for count in counts:
            folder = many_snapshot_project(Path(scratch) / f"p{count}", count)
            for name, tree in ((f"baseline ({baseline_commit})", baseline), ("herdstudio", ROOT)):
                seconds, rss, code = _timed_process(["info", folder], tree, timeout)
                shown = f"> {timeout:g} (stopped)" if seconds is None else f"{seconds:.1f}"
                print(f"| {count} | {name} | {shown} | {rss:.0f} | {code} |", flush=True)


if __name__ == "__main__":
    main()

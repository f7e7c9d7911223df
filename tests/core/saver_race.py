"""Two processes saving one project over and over while a third loads it: nothing lost?

``race(root, rounds)`` starts two saver processes (each saves its own variant of the
sample project ``rounds`` times, their masks differing, so each save removes the masks
the other's project.json named) and loads the project in this process until both end.
Used by tests/core/test_concurrent_save.py and benchmarks/bench_hardening.py.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from factories.project_samples import sample_project, write_photos

import herdstudio.core.project.disk.io as project_io
from herdstudio.core.errors import ProjectError
from herdstudio.core.project.disk.io import load_project, save_project

SAVER = textwrap.dedent(
    """
    import json, sys, time
    import os
    sys.path[:0] = [sys.argv[1], os.path.dirname(sys.argv[1])]
    from pathlib import Path
    from dataclasses import replace
    from factories.project_samples import sample_project
    from herdstudio.core.errors import ProjectError, ProjectLockedError
    import herdstudio.core.project.disk.io as project_io
    from herdstudio.core.project.disk.io import load_project, save_project

    if sys.argv[8] == "unlocked":  # the baseline: no lock, no reload on a racing save
        import contextlib
        project_io.folder_lock = lambda folder, wait: contextlib.nullcontext()
        project_io.LOAD_ATTEMPTS = 1

    photos, folder = [Path(p) for p in sys.argv[2:4]], Path(sys.argv[4])
    variant, rounds, go = int(sys.argv[5]), int(sys.argv[6]), Path(sys.argv[7])
    project = sample_project(photos, variant=variant)
    while not go.exists():
        time.sleep(0.005)
    saved = refused = lost = 0
    errors = []
    for k in range(rounds):
        project.parameters = replace(project.parameters, seed=1000 * variant + k)
        try:
            save_project(project, folder, wait=30.0)
            saved += 1
        except ProjectLockedError:
            refused += 1
        try:
            load_project(folder)
        except ProjectError as error:
            lost += 1
            errors.append(str(error))
    print(json.dumps({"saved": saved, "refused": refused, "lost": lost, "errors": errors[:3]}))
    """
)


def race(root: Path, rounds: int, *, unlocked: bool = False) -> dict:
    """Run the race in ``root``; returns counts: saves, refusals, failed loads, final state.

    ``unlocked`` runs the baseline: savers without the lock and loads that do not start
    over when project.json changes under them (herdstudio before the lock).
    """
    photos = write_photos(root / "photos")
    folder = root / "race.herd"
    save_project(sample_project(photos, variant=0), folder)
    go = root / "go"
    here = str(Path(__file__).parent)
    savers = [
        subprocess.Popen(
            [sys.executable, "-c", SAVER, here, *map(str, photos), str(folder), str(v)]
            + [str(rounds), str(go), "unlocked" if unlocked else "locked"],
            stdout=subprocess.PIPE,
            text=True,
        )
        for v in (1, 2)
    ]
    time.sleep(0.2)
    go.touch()
    attempts = project_io.LOAD_ATTEMPTS
    project_io.LOAD_ATTEMPTS = 1 if unlocked else attempts
    loads = failed = 0
    errors: list[str] = []
    started = time.perf_counter()
    try:
        while any(s.poll() is None for s in savers):
            try:
                load_project(folder)
            except ProjectError as error:
                failed += 1
                errors.append(str(error))
            loads += 1
    finally:
        project_io.LOAD_ATTEMPTS = attempts
    seconds = time.perf_counter() - started
    reports = [json.loads(s.communicate()[0]) for s in savers]
    try:
        final = load_project(folder)
        final_ok = final.parameters.seed // 1000 in (1, 2)
    except ProjectError as error:
        final_ok = False
        errors.append(str(error))
    return {
        "rounds": rounds,
        "saves": sum(r["saved"] for r in reports),
        "refused": sum(r["refused"] for r in reports),
        "saver_load_failures": sum(r["lost"] for r in reports),
        "reader_loads": loads,
        "reader_load_failures": failed,
        "final_loads": final_ok,
        "seconds": seconds,
        "errors": errors[:3] + [e for r in reports for e in r["errors"]][:3],
    }

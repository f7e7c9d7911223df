"""Ordering at flock scale: time, peak memory and cost of ``order_cycle`` from N=10 to 1000.

Usage (from the repository root; the data lives in ../shared/data)::

    nice python benchmarks/bench_order_scale.py [--sizes 10 30 60 100 300 1000]
        [--families davis mpeg7] [--baseline-max 100] [--baseline-tree DIR]
    nice python benchmarks/bench_order_scale.py --e2e 300
    nice python benchmarks/bench_order_scale.py --cli 2 --sizes 1000 --families gallop \
        [--baseline-tree DIR]

Snapshot graphs come from real masks: ``davis`` = every annotated frame of the DAVIS
walking animals (bear, camel, dog, elephant: 312 frames), ``mpeg7`` = the 200 MPEG-7
silhouettes (10 classes), ``gallop`` = the 12 cut-outs of the Muybridge gallop example. N
masks are drawn from the family with a fixed seed; past the
family's size, jittered copies (rotation within 6 degrees, scale 0.9-1.1, a shear within
0.08, then a 1-2 px erosion or dilation) make up the count, as the many near-identical
birds of a flock photo. Distances are herdstudio's defaults (100 points, the default cost) and
are cached in ``$TMPDIR/herdstudio-bench-scale`` (not timed).

``--cli RUNS`` instead times the command ``herdstudio order --distances MATRIX --json``
as a process (start-up, loading and checking the matrix and the quality verdict
included) with ``/usr/bin/time``: wall and CPU (user + sys) seconds and peak RSS, RUNS
times, alternating with ``--baseline-tree`` if given.

``--e2e N`` instead builds a one-view project of N DAVIS cut-outs (80 px high, as the
birds of a flock photo) on a mosaic photo in a temporary folder and times
``herdstudio run PROJECT --export OUT`` on it; the run's log shows each step's time.

Each row runs in its own subprocess (so peak RSS, ``VmHWM``, is the row's own, the
interpreter and numpy included) and orders the matrix with ``cycle="auto"`` (both
kinds, as ``herdstudio order`` does), seed 0. ``default`` is today's default optimizer
(exhaustive up to 10 kept snapshots, the full-neighbourhood local search up to 60, the
candidate-list search above); ``baseline`` is the default optimizer of before this
change (the same, but with the full-neighbourhood search at every size), run up to
``--baseline-max`` snapshots (at 120 it took 28.5 s and 310 MB; at 300 it does not
finish in reasonable time). ``cost`` is Eq. 5 of the chosen loop, ``L`` its length.
With ``--baseline-tree DIR`` (an older checkout, e.g. ``git archive 7b3400f``) the
baseline is instead that tree's default optimizer, run at every size right after this
tree's, and ``same`` says whether both found the same cycle (order and outliers).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parent.parent
DATA = REPO.parent / "shared" / "data"
CACHE = Path(tempfile.gettempdir()) / "herdstudio-bench-scale"
DAVIS = ("bear", "camel", "dog", "elephant")


def family_masks(family: str) -> list[np.ndarray]:
    """The real masks of a family, cropped to their bounding box and at most 240 px high."""
    from PIL import Image

    if family == "davis":
        root = DATA / "davis-animals" / "Annotations" / "480p"
        files = [p for s in DAVIS for p in sorted((root / s).glob("*.png"))]
    elif family == "gallop":
        files = sorted((REPO / "examples" / "muybridge-gallop" / "masks").glob("*.png"))
    else:
        files = sorted((DATA / "mpeg7-dev" / "shapes").glob("*.gif"))
    masks = []
    for path in files:
        with Image.open(path) as image:
            mask = np.asarray(image.convert("L")) > 0
        rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
        mask = mask[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]
        scale = min(1.0, 240 / mask.shape[0])
        if scale < 1:
            size = (max(1, round(mask.shape[1] * scale)), max(1, round(mask.shape[0] * scale)))
            mask = cv2.resize(mask.astype(np.uint8), size, interpolation=cv2.INTER_AREA) > 0
        masks.append(np.pad(mask, 8))
    return masks


def jittered(mask: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A slightly rotated, scaled, sheared, eroded or dilated copy of a mask."""
    h, w = mask.shape
    pad = max(h, w) // 4
    image = np.pad(mask, pad).astype(np.uint8) * 255
    center = (image.shape[1] / 2, image.shape[0] / 2)
    matrix = cv2.getRotationMatrix2D(center, rng.uniform(-6, 6), rng.uniform(0.9, 1.1))
    matrix[0, 1] += rng.uniform(-0.08, 0.08)
    warped = cv2.warpAffine(image, matrix, image.shape[::-1], flags=cv2.INTER_LINEAR) > 127
    kernel = np.ones((3, 3), np.uint8)
    steps = int(rng.integers(1, 3))
    op = cv2.erode if rng.random() < 0.5 else cv2.dilate
    out = op(warped.astype(np.uint8), kernel, iterations=steps) > 0
    return out if out.sum() > 0.5 * mask.sum() else warped


def masks_for(family: str, n: int, seed: int = 0) -> list[np.ndarray]:
    """N masks: a seeded draw of the family's masks, then jittered copies past its size."""
    base = family_masks(family)
    rng = np.random.default_rng(seed)
    if n <= len(base):
        return [base[i] for i in sorted(rng.choice(len(base), n, replace=False))]
    extra = [jittered(base[int(rng.integers(len(base)))], rng) for _ in range(n - len(base))]
    return base + extra


def matrix_for(family: str, n: int) -> Path:
    """The cached distance matrix file of N masks of a family (computed if missing)."""
    from herdstudio.core.order.shape_context import distance_matrix

    CACHE.mkdir(parents=True, exist_ok=True)
    path = CACHE / f"{family}-{n}.npy"
    if not path.exists():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # masks with specks: the largest piece is used
            matrix = distance_matrix(masks_for(family, n))
        np.save(path, matrix)
    return path


def child(path: str, method: str) -> None:
    """One row, in this process: order the matrix and print a JSON line."""
    from herdstudio.core.order.path import sparse as path_sparse
    from herdstudio.core.order.path.motion import order_cycle

    if method == "baseline":  # the optimizer before candidate lists: full neighbourhood
        path_sparse.FULL_LIMIT = 10**9
        method = "default"
    matrix = np.load(path)
    start = time.perf_counter()
    result = order_cycle(matrix, method=method, rng=0)
    seconds = time.perf_counter() - start
    row = {
        "seconds": seconds,
        "peak_mb": peak_rss_mb(),
        "cost": result.loop_costs[result.kind],
        "kind": result.kind,
        "length": len(result.order),
        "outliers": len(result.outliers),
        "order": [int(i) for i in result.order],
        "outlier_ids": [int(i) for i in result.outliers],
    }
    print(json.dumps(row))


def peak_rss_mb() -> float:
    """This process's peak RSS: ``VmHWM`` (of this program alone; ``ru_maxrss`` also
    counts the parent's memory at the fork), ``ru_maxrss`` where /proc is missing."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def run_row(path: Path, method: str, timeout: float, tree: Path = REPO) -> dict | None:
    env = dict(os.environ, PYTHONPATH=str(tree))
    command = [sys.executable, __file__, "--child", str(path), method]
    try:
        done = subprocess.run(command, capture_output=True, text=True, env=env, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None
    if done.returncode != 0:
        raise RuntimeError(done.stderr)
    return json.loads(done.stdout.strip().splitlines()[-1])


def cell(row: dict | None) -> str:
    if row is None:
        return "timed out | | |"
    return (
        f"{row['seconds']:.2f} | {row['peak_mb']:.0f} | {row['cost']:.4f} "
        f"| {row['kind']} L={row['length']}"
    )


def flock_project(n: int, folder: Path) -> Path:
    """A one-view project of ``n`` DAVIS-animal cut-outs (80 px high) on a mosaic photo."""
    from PIL import Image

    from herdstudio.core.project.disk.io import new_project, save_project
    from herdstudio.core.project.model import Snapshot

    rng = np.random.default_rng(1)
    masks = []
    for mask in masks_for("davis", n):
        scale = 80 / mask.shape[0]
        size = (max(8, round(mask.shape[1] * scale)), 80)
        masks.append(cv2.resize(mask.astype(np.uint8), size, interpolation=cv2.INTER_AREA) > 0)
    columns, cell_w, cell_h = 20, max(m.shape[1] for m in masks) + 10, 100
    rows = -(-n // columns)
    photo = np.zeros((rows * cell_h, columns * cell_w, 3), dtype=np.uint8)
    photo[:] = (90, 120, 70)
    photo = np.clip(photo + rng.normal(0, 12, photo.shape), 0, 255).astype(np.uint8)
    places = []
    for i, mask in enumerate(masks):
        x, y = (i % columns) * cell_w + 5, (i // columns) * cell_h + 10
        h, w = mask.shape
        shade = np.linspace(60, 160, w)[None, :, None] + rng.normal(0, 10, (h, w, 3))
        region = photo[y : y + h, x : x + w]
        region[mask] = np.clip(shade, 0, 255).astype(np.uint8)[mask]
        places.append((x, y, w, h))
    folder.mkdir(parents=True, exist_ok=True)
    Image.fromarray(photo).save(folder / "flock.jpg", quality=92)
    project = new_project([folder / "flock.jpg"], templates=["quadruped"])
    view = next(iter(project.views))
    for i, (mask, bbox) in enumerate(zip(masks, places, strict=True)):
        sid = f"a{i + 1:04d}"
        project.snapshots[sid] = Snapshot(sid, view, mask, bbox, name=f"animal {i + 1}")
    return save_project(project, folder / "flock.herd")


def cli_row(path: Path, tree: Path) -> dict:
    """``herdstudio order --distances PATH --json`` as a process of ``tree``: wall and CPU
    seconds, peak RSS (``/usr/bin/time``), the cycle."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    command = ["/usr/bin/time", "-f", "TIME %e %U %S %M", sys.executable, "-m", "herdstudio"]
    command += ["order", "--distances", str(path), "--json"]
    load = os.getloadavg()[0]  # cwd: ``-m`` puts it first on sys.path, before PYTHONPATH
    done = subprocess.run(command, capture_output=True, text=True, env=env, cwd=tree, check=True)
    wall, user, system, rss = done.stderr.strip().splitlines()[-1].split()[1:]
    cycle = json.loads(done.stdout)
    return {
        "wall": float(wall),
        "cpu": float(user) + float(system),
        "mb": int(rss) / 1024,
        "load": load,
        "cycle": (cycle["cycle"], cycle["order"], cycle["outliers"]),
    }


def cli_table(families: list[str], sizes: list[int], tree: Path | None, runs: int) -> None:
    """Time the ``order --distances`` command on each family's matrix, this tree and
    ``tree`` alternating, ``runs`` times each."""
    print("| graph | N | run | tree | wall s | CPU s | MB | load | same cycle |")
    print("|---|---|---|---|---|---|---|---|---|")
    trees = [("this", REPO)] + ([("baseline", tree.resolve())] if tree else [])
    for family in families:
        for n in sizes:
            path = matrix_for(family, n)
            for run in range(1, runs + 1):
                rows = {name: cli_row(path, root) for name, root in trees}
                same = len({str(row["cycle"]) for row in rows.values()}) == 1
                for name, row in rows.items():
                    print(
                        f"| {family} | {n} | {run} | {name} | {row['wall']:.1f} | "
                        f"{row['cpu']:.1f} | {row['mb']:.0f} | {row['load']:.1f} | {same} |",
                        flush=True,
                    )


def end_to_end(n: int) -> None:
    """Build an N-snapshot project and time ``herdstudio run --export`` on it."""
    work = Path(tempfile.mkdtemp(prefix="herdstudio-e2e-"))
    project = flock_project(n, work)
    env = dict(os.environ, PYTHONPATH=str(REPO), QT_QPA_PLATFORM="offscreen")
    command = [sys.executable, "-m", "herdstudio", "run", str(project), "--export"]
    command.append(str(work / "out"))
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, env=env)
    seconds = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(done.stdout + done.stderr)
    print(
        f"run --export on {n} snapshots: {seconds:.1f} s, exit {done.returncode}, "
        f"peak RSS {peak:.0f} MB ({work})"
    )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", type=int, nargs="+", default=[10, 30, 60, 100, 300, 1000])
    parser.add_argument("--families", nargs="+", default=["davis", "mpeg7"])
    parser.add_argument("--baseline-max", type=int, default=100)
    parser.add_argument("--timeout", type=float, default=600)
    parser.add_argument("--baseline-tree", type=Path, help="an older tree as the baseline")
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    parser.add_argument("--e2e", type=int, metavar="N", help="time run --export on N snapshots")
    parser.add_argument(
        "--cli", type=int, metavar="RUNS", help="time `order --distances` RUNS times"
    )
    args = parser.parse_args()
    if args.child:
        child(*args.child)
        return
    if args.cli:
        cli_table(args.families, args.sizes, args.baseline_tree, args.cli)
        return
    if args.e2e:
        end_to_end(args.e2e)
        return
    if args.baseline_tree:
        print(f"baseline: {args.baseline_tree.resolve()}; load {os.getloadavg()[0]:.1f}")
    print(
        "| graph | N | default s | MB | cost | cycle | baseline s | MB | cost | cycle |"
        + " same |" * bool(args.baseline_tree)
    )
    print("|---|---|---|---|---|---|---|---|---|---|" + "---|" * bool(args.baseline_tree))
    for family in args.families:
        for n in args.sizes:
            path = matrix_for(family, n)
            new = run_row(path, "default", args.timeout)
            if args.baseline_tree:
                old = run_row(path, "default", args.timeout, args.baseline_tree.resolve())
                same = old is not None and new is not None and _cycle(old) == _cycle(new)
                print(f"| {family} | {n} | {cell(new)} | {cell(old)} | {same} |", flush=True)
                continue
            old = run_row(path, "baseline", args.timeout) if n <= args.baseline_max else None
            old_cell = cell(old) if n <= args.baseline_max else "not run | | |"
            print(f"| {family} | {n} | {cell(new)} | {old_cell} |", flush=True)


def _cycle(row: dict) -> tuple:
    return row["kind"], row["order"], row["outlier_ids"]


if __name__ == "__main__":
    main()

"""Proxy side-on herds (DAVIS clips, Muybridge sequences): steadiness and facing, tuned and
held out, this tree against a baseline tree.

Usage (from the repository root; the clips live in ../shared/data)::

    nice python benchmarks/bench_proxy_herds.py [--clips davis-bear] [--baseline 9afeccc]

Each proxy herd (``proxy_herds``: eight frames of one animal moving side-on, pasted in a
row at body sizes 1.25x down to 0.8x, shuffled) goes through the whole pipeline
(``run_pipeline``, each tree's defaults) in a subprocess, as ``bench_real_herds`` runs a
COCO photo, and is measured with its code: the outline and body centre's spread and
worst jump as a share of the sprite width, the cycle's frames and verdict, how many
snapshots were left out, and each snapshot's facing against the clip's. The issue's
target for unseen side-on herds: spread <= 3%, jump <= 6%, every facing right.

A second check mirrors each animal of the herd with probability 1/2 (``--seeds`` herds
per clip) and counts the facings called right by the heading step alone, and the wrong
ones at confidence >= 0.9: the per-snapshot facing, not only the herd's.
The clips in ``proxy_herds.TUNED`` may be looked at while changing cues; those in
``HELD_OUT`` are only measured.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "benchmarks"))

import proxy_herds  # noqa: E402
from bench_real_herds import measure, run_and_save, run_worker  # noqa: E402
from herd_data import extract_tree  # noqa: E402

BASELINE = "9afeccc"  # main before this round of issue 19
HIGH = 0.9
KEYS = ("frames", "outline spread, default", "outline jump, default")
KEYS += ("body spread, default", "body jump, default", "left out", "verdict")


def worker(key: str, out: Path) -> None:
    """``name`` or ``name:sSEED``: run the pipeline on the proxy herd (seed 0 or SEED);
    ``name:mSEED``: only the heading of the herd with animals mirrored at random; facts
    in ``out``.json."""
    name, _, mirrored = key.partition(":m")
    if not mirrored:
        name, _, seed = name.partition(":s")
        project, names, _ = proxy_herds.proxy_project(name, out.parent, seed=int(seed or 0))
        run_and_save(project, names, out)
        return
    from herdstudio.core.pose import heading

    project, _, truth = proxy_herds.proxy_project(name, out.parent, seed=int(mirrored), mirror=True)
    found = heading.compute_heading(project, "side")
    rows = {s: [f, float(found.confidence[s]), truth[s]] for s, f in found.snapshots.items()}
    out.with_suffix(".json").write_text(json.dumps(rows))


def facing_cell(called: dict[str, list], truth: dict[str, str]) -> str:
    """``right/all`` facings, and how many wrong ones have confidence >= HIGH."""
    right = sum(called[s][0] == truth[s] for s in truth)
    high = sum(called[s][0] != truth[s] and called[s][1] >= HIGH for s in truth)
    return f"{right}/{len(truth)} hi{high}"


def herd_row(name: str, tree: Path, tmp: Path, label: str, seed: int = 0) -> dict[str, object]:
    """The pipeline's numbers on the proxy herd ``seed`` as pasted (all one facing)."""
    key = f"{name}:s{seed}"
    facts, frames = run_worker(key, tree, tmp / f"{name}-s{seed}-{label}", __file__)
    numbers = measure(facts, frames)
    row = {k: numbers[k] for k in KEYS}
    clip = proxy_herds.CLIPS[name]
    facing = facts.get("facing")
    if facing is None:
        row["facing right"] = "-"
    else:
        truth = dict.fromkeys(facing["snapshots"], clip.facing)
        row["facing right"] = facing_cell(facing["snapshots"], truth)
        row["herd"] = facing["herd"]
    return row


def mirrored_row(name: str, tree: Path, tmp: Path, label: str, seeds: int) -> str:
    """Facings right over ``seeds`` herds of the clip mirrored at random (heading only)."""
    right = total = high = 0
    for seed in range(seeds):
        key = f"{name}:m{seed}"
        out = tmp / f"{name}-m{seed}-{label}"
        _heading_only(key, tree, out)
        rows = json.loads(out.with_suffix(".json").read_text())
        right += sum(r[0] == r[2] for r in rows.values())
        high += sum(r[0] != r[2] and r[1] >= HIGH for r in rows.values())
        total += len(rows)
    return f"{right}/{total} hi{high}"


def _heading_only(key: str, tree: Path, out: Path) -> None:
    """The heading-only worker in a subprocess with ``tree`` on PYTHONPATH."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    command = [sys.executable, __file__, "--worker", key, "--out", str(out)]
    done = subprocess.run(command, env=env, cwd=out.parent, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{key} with {tree} failed:\n{done.stderr[-3000:]}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    every = [*proxy_herds.TUNED, *proxy_herds.HELD_OUT]
    parser.add_argument("--clips", nargs="*", default=every, choices=every)
    parser.add_argument("--baseline", default=BASELINE)
    parser.add_argument("--seeds", type=int, default=3, help="mirrored herds per clip")
    parser.add_argument(
        "--herd-seeds", type=int, default=0, help="only this tree: N herds per clip, a row each"
    )
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker is not None:
        worker(args.worker, args.out)
        return 0
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores (shared), "
        f"python {platform.python_version()}; baseline {args.baseline}"
    )
    if args.herd_seeds:
        seeds_table(args.clips, args.herd_seeds)
        return 0
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        trees = {"baseline": extract_tree(args.baseline, tmp / "baseline"), "new": REPO}
        results = {}
        for name in args.clips:
            results[name] = {}
            for label, tree in trees.items():
                row = herd_row(name, tree, tmp, label)
                row["mirrored facing right"] = mirrored_row(name, tree, tmp, label, args.seeds)
                results[name][label] = row
            print(f"- {name} done", file=sys.stderr, flush=True)
    print_table(results, args.clips)
    return 0


def seeds_table(clips: list[str], seeds: int) -> None:
    """This tree only: the pipeline's numbers on ``seeds`` herds of each clip (other
    frames, order and sizes), one row each: how much one herd's numbers tell."""
    keys = ("frames", "outline spread, default", "outline jump, default")
    keys += ("body spread, default", "body jump, default", "left out", "facing right")
    print("| clip | seed | " + " | ".join(keys) + " |")
    print("|---" * (len(keys) + 2) + "|")
    with tempfile.TemporaryDirectory() as tmp_name:
        for name in clips:
            for seed in range(seeds):
                row = herd_row(name, REPO, Path(tmp_name), "new", seed)
                cells = " | ".join(_cell(row[k]) for k in keys)
                print(f"| {name} | {seed} | {cells} |", flush=True)


def print_table(results: dict[str, dict[str, dict]], clips: list[str]) -> None:
    """One row per measure, one column per clip (tuned, then held out): baseline → new."""
    head = [f"{c} ({'tuned' if c in proxy_herds.TUNED else 'held out'})" for c in clips]
    print("| measure (baseline → new) | " + " | ".join(head) + " |")
    print("|---" * (len(clips) + 1) + "|")
    keys = list(next(iter(results.values()))["new"])
    for key in keys:
        cells = [
            f"{_cell(results[c]['baseline'].get(key, '-'))} → {_cell(results[c]['new'][key])}"
            for c in clips
        ]
        print(f"| {key} | " + " | ".join(cells) + " |")


def _cell(value: object) -> str:
    return f"{value:.1f}" if isinstance(value, float) else str(value)


if __name__ == "__main__":
    raise SystemExit(main())

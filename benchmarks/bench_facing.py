"""Facing per animal on the labelled COCO herd photos, this tree against a baseline tree.

Usage (from the repository root; the photos live in ../shared/data/coco-herds)::

    nice python benchmarks/bench_facing.py [--baseline 7b3400f] [--photos 597 312]
        [--sheet wrong.png]

Each photo becomes one project: one snapshot per labelled animal (its COCO instance
polygons for the train photos, its panoptic segment for the val photos 5992 and 7108;
11760 has boxes only and is skipped), the species' template, and the view's heading
estimated as ``run`` does (``heading.compute_heading``, the whole herd at once). Against
the hand labels (``labels-facing-view-pose.csv``): accuracy on the animals labelled left
or right (a "cannot tell" counts as not right), how many wrong facings carry a confidence
>= 0.9, and how many are called "cannot tell" (of those labelled left/right, and of those
labelled toward / away / unclear). The photos tuned on and those kept aside are separate
columns; "as fitted" counts a "cannot tell" as the herd's facing, which its fit follows.
Ten herds of eight Weizmann horses (all photographed facing left, each mirrored at
random) are a third column. Each summary also gives the accuracy on the labels marked
"high" confidence only, and ``--sheet PATH`` writes this tree's wrongly called cut-outs,
captioned, as one PNG to look at. The baseline runs the same code from ``git archive
BASELINE`` in a subprocess.

``facing_rows(photo_id)`` is importable (``bench_real_herds`` reuses it).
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

import cv2
import numpy as np

REPO = Path(__file__).resolve().parent.parent
TREE = Path(os.environ.get("BENCH_FACING_TREE", str(REPO)))
sys.path.insert(0, str(TREE))

from herd_data import HELD_OUT, TUNED, extract_tree, photo_project  # noqa: E402

from herdstudio.core.pose import heading  # noqa: E402
from herdstudio.core.project.model import Project, Snapshot, View  # noqa: E402

WEIZMANN = REPO.parent / "shared" / "data" / "weizmann-horse" / "figure_ground"
HERDS = 10  # Weizmann herds of 8 horses (every 4th horse, 1..317), each mirrored at random
BASELINE = "7b3400f"  # main before issue 19
HIGH = 0.9


def facing_rows(photo_id: int) -> list[dict]:
    """One row per labelled animal of a photo: its label, the facing called and the
    confidence, and the herd's facing (and confidence where the tree has one)."""
    if photo_id == 11760:
        return []  # boxes only: no masks to estimate a facing from
    project, truth = photo_project(photo_id)
    estimate = heading.compute_heading(project, "side")
    herd_confidence = getattr(estimate, "herd_confidence", None)
    return [
        {
            "photo": photo_id,
            "snapshot": sid,
            "annotation": row["annotation_id"],
            "label": row["facing"],
            "sure": row["confidence"] == "high",
            "called": estimate.snapshots[sid],
            "confidence": float(estimate.confidence[sid]),
            "herd": estimate.facing,
            "herd_confidence": herd_confidence,
        }
        for sid, row in truth.items()
    ]


def weizmann_project(herd: int) -> tuple[Project, dict[str, str]]:
    """Herd ``herd`` of Weizmann horses (all photographed facing left; each mirrored with
    probability 1/2, seeded) and each snapshot's true facing."""
    rng = np.random.default_rng(100 + herd)
    project = Project()
    project.views["side"] = View("side", "missing.png", "side", "horse")
    truth = {}
    for k in range(8):
        number = 1 + 4 * (8 * herd + k)
        mask = cv2.imread(str(WEIZMANN / f"horse{number:03d}.jpg"), cv2.IMREAD_GRAYSCALE) > 128
        half = (mask.shape[1] // 2, mask.shape[0] // 2)
        mask = cv2.resize(mask.astype(np.uint8), half, interpolation=cv2.INTER_NEAREST) > 0
        mirrored = bool(rng.random() < 0.5)
        mask = mask[:, ::-1] if mirrored else mask
        ys, xs = np.nonzero(mask)
        crop = np.ascontiguousarray(mask[ys.min() : ys.max() + 1, xs.min() : xs.max() + 1])
        sid = f"w{number:03d}"
        project.snapshots[sid] = Snapshot(sid, "side", crop, (k * 300, 0, *crop.shape[::-1]))
        truth[sid] = "right" if mirrored else "left"
    return project, truth


def weizmann_rows(herd: int) -> list[dict]:
    """``facing_rows`` for herd ``herd`` of Weizmann horses (``weizmann_project``): a
    held-out check on real silhouettes."""
    project, truth = weizmann_project(herd)
    estimate = heading.compute_heading(project, "side")
    return [
        {
            "photo": f"weizmann-{herd}",
            "snapshot": sid,
            "annotation": sid,
            "label": label,
            "sure": True,
            "called": estimate.snapshots[sid],
            "confidence": float(estimate.confidence[sid]),
            "herd": estimate.facing,
            "herd_confidence": getattr(estimate, "herd_confidence", None),
        }
        for sid, label in truth.items()
    ]


def rows_of(key: str) -> list[dict]:
    """The rows of one photo id, or of ``weizmann-K``."""
    if key.startswith("weizmann-"):
        return weizmann_rows(int(key.split("-")[1]))
    return facing_rows(int(key))


def summary(rows: list[dict]) -> dict[str, float | int]:
    """Accuracy on left/right labels, wrong at >= HIGH, cannot-tell counts."""
    sided = [r for r in rows if r["label"] in ("left", "right")]
    right = [r for r in sided if r["called"] == r["label"]]
    unknown = [r for r in sided if r["called"] not in ("left", "right")]
    wrong_high = [
        r for r in sided if r["called"] in ("left", "right") and r["called"] != r["label"]
    ]
    worst = max((r["confidence"] for r in wrong_high), default=0.0)
    wrong_high = [r for r in wrong_high if r["confidence"] >= HIGH]
    others = [r for r in rows if r["label"] not in ("left", "right")]
    sure = [r for r in sided if r.get("sure", True)]
    fitted = [
        r for r in sided if (r["herd"] if r["called"] == "unknown" else r["called"]) == r["label"]
    ]
    return {
        "sided": len(sided),
        "right": len(right),
        "accuracy": len(right) / len(sided) if sided else float("nan"),
        "fitted": len(fitted) / len(sided) if sided else float("nan"),
        "sure": len(sure),
        "sure_right": sum(r["called"] == r["label"] for r in sure),
        "wrong_high": len(wrong_high),
        "worst": worst,
        "unknown_sided": len(unknown),
        "others": len(others),
        "unknown_others": sum(r["called"] not in ("left", "right") for r in others),
    }


def contact_sheet(rows: list[dict], path: Path, size: int = 160) -> int:
    """Write the cut-outs of the wrongly called animals, each captioned with photo,
    snapshot, label, call and confidence, to ``path`` (PNG); the number drawn."""
    tiles = []
    for r in rows:
        if r["label"] not in ("left", "right") or r["called"] == r["label"]:
            continue
        photo = str(r["photo"])
        project = (
            weizmann_project(int(photo.split("-")[1]))[0]
            if photo.startswith("weizmann-")
            else photo_project(int(photo))[0]
        )
        mask = project.snapshots[r["snapshot"]].mask.astype(np.uint8) * 255
        scale = (size - 8) / max(mask.shape)
        shape = (max(1, round(mask.shape[1] * scale)), max(1, round(mask.shape[0] * scale)))
        mask = cv2.resize(mask, shape, interpolation=cv2.INTER_NEAREST)
        tile = np.full((size + 20, size, 3), 60, np.uint8)
        tile[20 : 20 + mask.shape[0], 4 : 4 + mask.shape[1]] = mask[..., None]
        caption = (
            f"{photo[-6:]} {r['snapshot']} {r['label'][0]}>{r['called'][0]} {r['confidence']:.2f}"
        )
        cv2.putText(tile, caption, (2, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.36, (80, 80, 255), 1)
        tiles.append(tile)
    drawn = len(tiles)
    if tiles:
        tiles += [np.zeros_like(tiles[0])] * (-drawn % 6)
        lines = [np.hstack(tiles[k : k + 6]) for k in range(0, len(tiles), 6)]
        cv2.imwrite(str(path), np.vstack(lines))
    return drawn


def baseline_rows(photos: list[str], baseline: str, tmp: Path) -> list[dict]:
    """``facing_rows`` of each photo with the tree of commit ``baseline``."""
    tree = extract_tree(baseline, tmp / f"baseline-{baseline}")
    env = dict(os.environ, BENCH_FACING_TREE=str(tree), PYTHONPATH=str(tree))
    command = [sys.executable, __file__, "--rows", *photos]
    done = subprocess.run(command, env=env, capture_output=True, text=True, cwd=tmp)
    if done.returncode != 0:
        raise RuntimeError(f"baseline run failed:\n{done.stderr}")
    return json.loads(done.stdout)


def _cell(s: dict) -> str:
    if not s["sided"]:
        return f"  -      hi- ?{s['unknown_others']}/{s['others']}"
    return (
        f"{s['right']:>2}/{s['sided']:<2} hi{s['wrong_high']} w{s['worst']:.2f} "
        f"?{s['unknown_sided']} ?{s['unknown_others']}/{s['others']}"
    )


def table(new: list[dict], old: list[dict], photos: list[int], baseline: str = BASELINE) -> None:
    """Per photo and per column (tuned / held out): baseline and this tree."""
    print("cell: right/labelled left or right, hi = wrong at conf >= 0.9,")
    print("      w = the highest confidence of a wrong facing,")
    print("      ?N = 'cannot tell' among left/right-labelled, ?M/K among toward/away/unclear")
    print(f"{'photo':<12}{'set':<10}{'baseline ' + baseline:<28}{'this tree':<28}herd (this)")
    horses = tuple(p for p in photos if str(p).startswith("weizmann-"))
    for group, members in (("tuned", TUNED), ("held out", HELD_OUT), ("weizmann", horses)):
        chosen = [p for p in photos if p in members]
        if not chosen:
            continue
        for p in chosen if group != "weizmann" else ():
            n = [r for r in new if r["photo"] == p]
            o = [r for r in old if r["photo"] == p]
            herd = n[0]["herd"] + (
                f" {n[0]['herd_confidence']:.2f}" if n[0]["herd_confidence"] is not None else ""
            )
            print(f"{p!s:<12}{group:<10}{_cell(summary(o)):<28}{_cell(summary(n)):<28}{herd}")
        n = [r for r in new if r["photo"] in chosen]
        o = [r for r in old if r["photo"] in chosen]
        ns, os_ = summary(n), summary(o)
        print(
            f"{'all ' + group:<22}{_cell(os_):<28}{_cell(ns):<28}"
            f"acc {os_['accuracy']:.0%} -> {ns['accuracy']:.0%}, "
            f"as fitted {os_['fitted']:.0%} -> {ns['fitted']:.0%}, "
            f"high-confidence labels {os_['sure_right']}/{os_['sure']} -> "
            f"{ns['sure_right']}/{ns['sure']}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--photos", type=int, nargs="*", default=[*TUNED, *HELD_OUT])
    parser.add_argument("--baseline", default=BASELINE)
    parser.add_argument("--rows", nargs="*", help=argparse.SUPPRESS)
    parser.add_argument("--herds", type=int, default=HERDS, help="Weizmann herds (0: none)")
    parser.add_argument("--detail", action="store_true", help="print every animal's row")
    parser.add_argument("--sheet", type=Path, help="PNG of this tree's wrong calls' cut-outs")
    args = parser.parse_args()
    if args.rows is not None:  # the baseline subprocess: rows as JSON
        print(json.dumps([r for p in args.rows for r in rows_of(p)]))
        return
    print(f"python {platform.python_version()}, {os.cpu_count()} cores, {platform.machine()}")
    keys = [str(p) for p in args.photos] + [f"weizmann-{k}" for k in range(args.herds)]
    new = [r for p in keys for r in rows_of(p)]
    with tempfile.TemporaryDirectory() as tmp:
        old = baseline_rows(keys, args.baseline, Path(tmp))
    if args.detail:
        for n, o in zip(new, old, strict=True):
            print(
                f"{n['photo']:>6} {n['snapshot']} {n['label']:<8} "
                f"old {o['called']:<6}{o['confidence']:.2f}  new {n['called']:<8}"
                f"{n['confidence']:.2f}"
            )
    table(new, old, [int(p) if p.isdigit() else p for p in keys], args.baseline)
    if args.sheet is not None:
        print(f"{contact_sheet(new, args.sheet)} wrong calls drawn in {args.sheet}")


if __name__ == "__main__":
    main()

"""Left out with a reason, against the hand labels; and each cycle's verdict.

Usage (from the repository root; the COCO photos live in ../shared/data/coco-herds)::

    nice python benchmarks/bench_left_out.py [--baseline 7b3400f]

For each labelled COCO photo with masks (train: instances JSON through pycocotools; val
5992 and 7108: panoptic PNG segments) a project is made directly (one side view, one
snapshot per labelled animal, masks cropped to their box, default parameters) and each
view is ordered (``ordering.compute_cycle``). Every labelled animal then gets a row
(``left_out_rows``): its labels and why it is not in the cycle ("" if it is).

- *positives*: labelled view front or rear, pose lying, or visible fragment; *recall* is
  the share of them left out with a reason (any reason but "not chosen by the optimizer");
- *negatives*: view side, visible whole, pose standing/walking/running/flying; *wrongly
  left out* is the share of them left out;
- *flagged*: kept in the cycle but flagged with a reason (a calf whose shape fits, a view
  kept because it is pinned or because fewer than 3 snapshots would be left);
- *precision*: of the left-out animals, the share that are positives (strict) or are not
  negatives (lenient: oblique, cut, occluded and unclear ones count as right).

Columns: the photos tuned on (``TUNED``) and those kept aside (``HELD_OUT``). The baseline
is the tree of commit ``--baseline`` (``git archive`` into a temporary folder), run in a
subprocess of this script with that tree first on the path, in the same run. Then the
cycle verdict (``quality.cycle_quality``) of each photo and of the two examples.
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
if "--tree" in sys.argv:  # the baseline run: that tree first on the path
    sys.path.insert(0, sys.argv[sys.argv.index("--tree") + 1])
else:
    sys.path.insert(0, str(REPO))

from herd_data import HELD_OUT, TUNED, extract_tree, photo_project  # noqa: E402

from herdstudio.core.order import ordering  # noqa: E402

MOVING = {"standing", "walking", "running", "flying"}
EXAMPLES = ("muybridge-gallop", "bird-flock")


def left_out_rows(photo_id: int) -> list[dict]:
    """One row per labelled animal: labels, snapshot id, and why it is left out ("")."""
    project, by_id = photo_project(photo_id)
    with warnings.catch_warnings():  # "only the largest piece is used": not measured here
        warnings.simplefilter("ignore")
        project.distances["side"] = ordering.compute_distances(project, "side")
        project.cycles["side"] = ordering.compute_cycle(project, "side")
    reasons = ordering.left_out_reasons(project, "side")
    flagged = getattr(ordering, "flagged_reasons", lambda p, v: {})(project, "side")
    return [
        {
            "photo": photo_id,
            "snapshot": sid,
            "annotation": row["annotation_id"],
            "view": row["view"],
            "pose": row["pose"],
            "visible": row["visible"],
            "reason": reasons.get(sid, ""),
            "flagged": flagged.get(sid, ""),
            "positive": _positive(row),
            "negative": _negative(row),
        }
        for sid, row in by_id.items()
    ]


def _positive(row: dict) -> bool:
    return (
        row["view"] in ("front", "rear") or row["pose"] == "lying" or row["visible"] == "fragment"
    )


def _negative(row: dict) -> bool:
    return row["view"] == "side" and row["visible"] == "whole" and row["pose"] in MOVING


def _left_out(row: dict) -> bool:
    return bool(row["reason"]) and row["reason"] != "not chosen by the optimizer"


def scores(rows: list[dict]) -> dict[str, str]:
    """Recall, wrongly left out and precision (strict, lenient) as 'k/n (p%)' strings."""

    def share(k: int, n: int) -> str:
        return f"{k}/{n} ({k / n:.0%})" if n else "-"

    pos = [r for r in rows if r["positive"]]
    neg = [r for r in rows if r["negative"]]
    out = [r for r in rows if _left_out(r)]
    return {
        "recall (front/rear/lying/fragment left out)": share(sum(map(_left_out, pos)), len(pos)),
        "... or flagged and kept (pinned, or 3 must stay)": share(
            sum(_left_out(r) or bool(r["flagged"]) for r in pos), len(pos)
        ),
        "side/whole/moving wrongly left out": share(sum(map(_left_out, neg)), len(neg)),
        "... or wrongly flagged": share(
            sum(_left_out(r) or bool(r["flagged"]) for r in neg), len(neg)
        ),
        "precision, strict": share(sum(r["positive"] for r in out), len(out)),
        "precision, lenient": share(sum(not r["negative"] for r in out), len(out)),
    }


def verdicts(photos: tuple[int, ...]) -> dict[str, str]:
    """The cycle verdict of each photo and example (this tree only)."""
    from herdstudio.core.order.quality import stored_quality
    from herdstudio.core.project.disk.io import load_project

    out = {}
    for photo in photos:
        project, _ = photo_project(photo)
        project.distances["side"] = ordering.compute_distances(project, "side")
        project.cycles["side"] = ordering.compute_cycle(project, "side")
        quality = stored_quality(project.cycles["side"], project.distances["side"])
        out[str(photo)] = quality.text if quality else "-"
    for name in EXAMPLES:
        project = load_project(REPO / "examples" / name)
        for view in project.views:
            project.distances[view] = ordering.compute_distances(project, view)
            project.cycles[view] = ordering.compute_cycle(project, view)
            quality = stored_quality(project.cycles[view], project.distances[view])
            out[f"{name} {view}"] = quality.text if quality else "-"
    return out


def baseline_rows(commit: str, photos: tuple[int, ...]) -> list[dict]:
    """``left_out_rows`` of every photo computed by the tree of ``commit``."""
    with tempfile.TemporaryDirectory() as tmp:
        extract_tree(commit, Path(tmp))
        command = [sys.executable, __file__, "--tree", tmp, "--rows", *map(str, photos)]
        done = subprocess.run(command, capture_output=True, text=True, check=True, cwd=tmp)
        return json.loads(done.stdout)


def table(columns: dict[str, list[dict]]) -> str:
    """A markdown table: one line per score, one column per tree and photo set."""
    scored = {name: scores(rows) for name, rows in columns.items()}
    names = list(scored)
    lines = ["| | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for key in next(iter(scored.values())):
        lines.append(f"| {key} | " + " | ".join(scored[n][key] for n in names) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="7b3400f")
    parser.add_argument("--tree", help=argparse.SUPPRESS)
    parser.add_argument("--rows", nargs="*", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.rows is not None:
        print(json.dumps([row for photo in args.rows for row in left_out_rows(photo)]))
        return
    photos = TUNED + HELD_OUT
    new = [row for photo in photos for row in left_out_rows(photo)]
    old = baseline_rows(args.baseline, photos)
    columns = {}
    for tree, rows in ((f"baseline {args.baseline}", old), ("this tree", new)):
        columns[f"{tree}, tuned"] = [r for r in rows if r["photo"] in TUNED]
        columns[f"{tree}, held out"] = [r for r in rows if r["photo"] in HELD_OUT]
    print(f"machine: {platform.machine()}, {platform.python_version()}, 2 cores shared\n")
    print(table(columns) + "\n")
    print("| photo | snapshot | view | pose | visible | baseline reason | reason now |")
    print("|---|---|---|---|---|---|---|")
    for o, n in zip(old, new, strict=True):
        now = n["reason"] or (f"in, flagged: {n['flagged']}" if n["flagged"] else "in")
        print(
            f"| {n['photo']} | {n['snapshot']} | {n['view']} | {n['pose']} | {n['visible']} "
            f"| {o['reason'] or 'in'} | {now} |"
        )
    print("\n| cycle | verdict |\n|---|---|")
    for name, text in verdicts(photos).items():
        print(f"| {name} | {text} |")


if __name__ == "__main__":
    main()

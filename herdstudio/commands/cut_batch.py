"""``herdstudio cut --project P --rects FILE | --all-proposals``: cut several boxes together.

The boxes are cut by ``core.cut.together.cut_all`` (herd-aware one by one, then a joint
graph cut sharing out the pixels two boxes claim), each becomes a snapshot as the cut
panel's "Cut all boxes" makes it, and unlocked earlier cuts that took a new animal's
pixels give them back (said on stderr). Saved atomically, once.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from herdstudio.commands.cut import give_back, herd_of, parse_rect, pick_view
from herdstudio.core.errors import MaskError

PROPOSAL_GROW = 0.05
"""A proposal's box is grown by this share per side before cutting (as the cut panel)."""


def read_rects(path: Path) -> list[tuple[float, float, float, float]]:
    """The boxes of FILE: a JSON list of [x, y, w, h], or one X,Y,W,H a line (# comments)."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise MaskError(f"--rects {path}: cannot read it ({error})") from None
    try:
        items = json.loads(text)
    except json.JSONDecodeError:
        items = None
    if isinstance(items, list):
        lines = [",".join(str(v) for v in item) if isinstance(item, list) else "" for item in items]
    else:
        lines = [ln.split("#")[0].strip() for ln in text.splitlines()]
        lines = [ln for ln in lines if ln]
    rects = []
    for number, line in enumerate(lines, start=1):
        try:
            rects.append(parse_rect(line))
        except MaskError as error:
            raise MaskError(f"--rects {path}, box {number}: {error}") from None
    if not rects:
        raise MaskError(f"--rects {path}: no box in it (one X,Y,W,H a line)")
    return rects


def _proposals(image: Any, members: list[Any]) -> list[tuple[float, float, float, float]]:
    """The proposals' boxes, grown a little, or a MaskError when none."""
    from herdstudio.core.cut.proposals import propose_boxes

    if not members:
        raise MaskError("--all-proposals: accept one cut first (proposals look like it)")
    height, width = image.shape[:2]
    rects = []
    for proposal in propose_boxes(image, members):
        x, y, w, h = proposal.bbox
        mx, my = max(4, round(PROPOSAL_GROW * w)), max(4, round(PROPOSAL_GROW * h))
        x0, y0 = max(0, x - mx), max(0, y - my)
        rects.append((x0, y0, min(width, x + w + mx) - x0, min(height, y + h + my) - y0))
    if not rects:
        raise MaskError("--all-proposals: no similar animal found; give --rects FILE")
    return rects


def run_batch(args: argparse.Namespace, max_side: int) -> int:
    """Cut the boxes together, add a snapshot per animal found, save once, report."""
    from herdstudio.core.cut.accept import new_snapshot
    from herdstudio.core.cut.together import cut_all
    from herdstudio.core.project.disk.imageio import load_image
    from herdstudio.core.project.disk.io import load_project, save_project

    rects = read_rects(args.rects) if args.rects is not None else None
    project = load_project(args.project)
    view_id = pick_view(project, args.view)
    image = load_image(project.image_path(view_id))
    members, free = herd_of(project, view_id)
    if rects is None:
        rects = _proposals(image, members)
    start = time.perf_counter()
    joint = cut_all(
        image, rects, members=members, free=free, iterations=args.iterations, max_side=max_side
    )
    seconds = time.perf_counter() - start
    if all(piece is None for piece in joint.animals):
        raise MaskError(f"{args.project}: no animal found in any of the {len(rects)} boxes")
    give_back(project, view_id, joint)
    added = []
    for number, (rect, piece) in enumerate(zip(rects, joint.animals, strict=True), start=1):
        if piece is None:
            print(f"box {number} ({_show(rect)}): no animal found", file=sys.stderr)
            continue
        name = f"{args.name}{number}" if args.name else ""
        cut_rect = tuple(round(v) for v in rect)
        snapshot = new_snapshot(
            project, view_id, piece.mask, piece.bbox, name=name, cut_rect=cut_rect
        )
        project.snapshots[snapshot.id] = snapshot
        added.append((number, snapshot))
    save_project(project)
    _report(args, added, seconds)
    return 0


def _show(rect: tuple[float, ...]) -> str:
    return ",".join(f"{v:g}" for v in rect)


def _report(args: argparse.Namespace, added: list[tuple[int, Any]], seconds: float) -> None:
    """The new ids on stdout (one a line, or JSON with --json), a summary on stderr."""
    if args.json:
        rows = [
            {"box": n, "id": s.id, "bbox": list(s.bbox), "area": int(s.mask.sum())}
            for n, s in added
        ]
        print(
            json.dumps(
                {"project": str(args.project), "added": rows, "seconds": round(seconds, 3)},
                indent=2,
            )
        )
        return
    for _, snapshot in added:
        print(snapshot.id)
    print(
        f"{args.project}: added {len(added)} snapshot(s), cut together in {seconds:.2f} s",
        file=sys.stderr,
    )

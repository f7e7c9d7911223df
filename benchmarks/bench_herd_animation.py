"""From a real herd photo to an exported animation, end to end, against the method before.

Usage (from the repository root; the COCO photos live in ../shared/data/coco-herds)::

    nice python benchmarks/bench_herd_animation.py [--photos 597 520] [--sheets benchmarks]

For each COCO herd photo with one species side-on (597, 520, 143, 154, 312) a project is
built from the COCO instance masks (pycocotools, one snapshot per animal), saved in a
temporary folder, and run through ``herdstudio run PROJECT --export OUT`` (the CLI, as a
user would). The gallop example (examples/muybridge-gallop) is run the same way.
Baseline, in the same run, on a copy of each project: the code before issue 11 (commit
``BASELINE``, extracted with ``git archive`` into the temporary folder and run as
``herdstudio run --export`` with that tree on PYTHONPATH; the project's parameters are
those of that version: no heading step, each fit choosing its own facing, sprites
anchored on the fitted root, every animal scaled to the median fit scale, Euclidean
shape cost, no tone matching).

Per cycle, on the exported frames (RGBA PNG), for two centres of each frame: the *body*
(centroid of the silhouette trunk, ``alignment.silhouette_trunk``: limbs opened away)
and the *outline* (alpha centroid of the whole sprite, legs, head and rider included).
For each: the *spread* (standard deviation over the cycle, the larger of x and y, as a
share of the sprite width: the issue's measure, the gallop's "1%" before issue 11), the
*range* (max - min, larger of x and y) and the *worst jump* (largest move between
consecutive frames, wrap-around included). The body centre is what a player sees
wobble; on a view anchored on the silhouette trunk it is near zero by construction, so
the outline centre is the independent check there. Then *heading agreement* (share of
cycle frames whose fitted skeleton faces the way the animal faces in the photo: ground
truth in ``PHOTOS``, from looking at the photos), the median fit IoU, the cycle length,
the left-out snapshots with reasons and the frames marked doubtful. A contact sheet of
each cycle (baseline row above, new row below, doubtful frames framed red) is written to
``benchmarks/herd_<photo>.png``; the COCO ones are git-ignored (the photos' licences
forbid redistribution and derivatives), only the gallop sheet (Muybridge, public
domain) is committed.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import platform
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from herdstudio.core.animate.alignment import silhouette_trunk  # noqa: E402
from herdstudio.core.animate.sprites import build_sprites  # noqa: E402
from herdstudio.core.order.ordering import left_out_reasons  # noqa: E402
from herdstudio.core.project.disk.io import load_project, save_project  # noqa: E402
from herdstudio.core.project.model import Project, Snapshot, View  # noqa: E402

BASELINE = "14fb650"  # main before issue 11
OLD_PARAMETERS = {"shape_cost": "euclidean", "match_colors": False}  # its defaults
# unknown to the baseline version:
NEW_PARAMETERS = ("auto_heading", "leave_out_partial", "normalize_size", "leave_out_view_pose")
DATA = REPO.parent / "shared" / "data" / "coco-herds"
GALLOP = REPO / "examples" / "muybridge-gallop"
PHOTOS = {  # id: (template, true facing in the photo by looking: all, or per snapshot)
    597: ("elephant", "right"),
    520: ("goose", None),  # 10-20 px birds in flight: facing not judged
    143: ("goose", None),  # perched birds, mostly seen from behind or the front
    154: ("horse", {"a01": "right", "a02": "right", "a03": "left"}),
    312: ("elephant", {"a01": "left", "a03": "left", "a04": "left", "a05": "left", "a06": "left"}),
}  # 312 a02 faces the camera: left out of the truth


def coco_project(image_id: int, template: str) -> Project:
    """A project with one snapshot per COCO instance of the photo's main species."""
    from pycocotools.coco import COCO

    with open(os.devnull, "w") as quiet:
        stdout, sys.stdout = sys.stdout, quiet
        try:
            coco = COCO(str(DATA / "coco-instances" / "instances_train2017.json"))
        finally:
            sys.stdout = stdout
    info = coco.loadImgs(image_id)[0]
    anns = coco.loadAnns(coco.getAnnIds(imgIds=image_id, iscrowd=False))
    cats = [a["category_id"] for a in anns]
    main = max(set(cats), key=cats.count)
    project = Project()
    photo = DATA / "images" / "train2017" / info["file_name"]
    project.views["side"] = View("side", str(photo), "side", template)
    chosen = sorted((a for a in anns if a["category_id"] == main), key=lambda a: a["bbox"][0])
    for i, ann in enumerate(chosen):
        mask = coco.annToMask(ann).astype(bool)
        ys, xs = np.nonzero(mask)
        x0, y0, x1, y1 = int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1
        sid = f"a{i + 1:02d}"
        project.snapshots[sid] = Snapshot(
            sid, "side", mask[y0:y1, x0:x1], (x0, y0, x1 - x0, y1 - y0)
        )
    return project


def baseline_tree(tmp: Path) -> Path:
    """The package and resources of commit ``BASELINE``, extracted under ``tmp``."""
    tree = tmp / f"baseline-{BASELINE}"
    if not tree.is_dir():
        archive = subprocess.run(
            [
                "git",
                "-C",
                str(REPO),
                "archive",
                "--format=tar",
                BASELINE,
                "herdstudio",
                "resources",
            ],
            capture_output=True,
            check=True,
        ).stdout
        with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
            tar.extractall(tree, filter="data")
    return tree


def as_baseline_project(folder: Path) -> None:
    """Rewrite a saved project's parameters as the baseline version knows them."""
    doc = json.loads((folder / "project.json").read_text())
    for name in NEW_PARAMETERS:
        doc["parameters"].pop(name, None)
    doc["parameters"].update(OLD_PARAMETERS)
    doc["results"].pop("headings", None)
    (folder / "project.json").write_text(json.dumps(doc))


def run_cli(folder: Path, out: Path, tree: Path) -> tuple[Project, list[np.ndarray], dict]:
    """``herdstudio run PROJECT --export OUT`` with ``tree`` on PYTHONPATH; the frames."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    command = [sys.executable, "-m", "herdstudio", "run", str(folder), "--export", str(out)]
    started = time.perf_counter()
    # cwd outside the repository: ``-m`` puts the cwd on sys.path before PYTHONPATH
    done = subprocess.run(command, env=env, cwd=out.parent, capture_output=True, text=True)
    seconds = time.perf_counter() - started
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{done.stderr}")
    project = load_project(folder)
    frames = [
        cv2.cvtColor(cv2.imread(str(p), cv2.IMREAD_UNCHANGED), cv2.COLOR_BGRA2RGBA)
        for p in sorted((out / "frames").glob("side_*.png"))
    ]
    return project, frames, {"seconds": seconds}


def centre_stats(frames: list[np.ndarray], closed: bool, *, body: bool) -> dict[str, float]:
    """Spread (standard deviation), range and worst jump of each frame's centre (``body``:
    the silhouette trunk's centroid; else the alpha centroid), as shares of the width."""
    width = frames[0].shape[1]
    centres = []
    for rgba in frames:
        if body:
            centres.append(silhouette_trunk(rgba[..., 3] > 127).centre)
            continue
        alpha = rgba[..., 3].astype(np.float64)
        ys, xs = np.mgrid[0 : alpha.shape[0], 0 : alpha.shape[1]]
        total = max(alpha.sum(), 1e-9)
        centres.append(((alpha * xs).sum() / total, (alpha * ys).sum() / total))
    c = np.array(centres)
    steps = np.diff(np.vstack([c, c[:1]]) if closed else c, axis=0)
    jump = float(np.max(np.hypot(steps[:, 0], steps[:, 1]))) if len(steps) else 0.0
    return {
        "spread": float(np.max(c.std(axis=0))) / width,
        "range": float(np.max(c.max(axis=0) - c.min(axis=0))) / width,
        "jump": jump / width,
    }


def heading_agreement(project: Project, truth: str | dict | None) -> float | None:
    """Share of cycle frames (with a known true facing) whose fit faces the way the
    animal faces in the photo."""
    if truth is None:
        return None
    order = project.cycles["side"].order
    facing = truth if isinstance(truth, dict) else dict.fromkeys(order, truth)
    hits = [
        bool(project.fits[s].placement["flip"]) == (facing[s] == "left")
        for s in order
        if s in project.fits and s in facing
    ]
    return sum(hits) / len(hits) if hits else None


def tucked_limbs(project: Project) -> int:
    """Legs (``alignment.leg_joints``, with all below them) of the cycle's fits that have
    under 30% of their drawn area outside the trunk: folded into the body."""
    from herdstudio.core.animate.alignment import leg_joints
    from herdstudio.core.pose.posing import bone_outlines, view_template

    template = view_template(project, "side")
    joints, parents = template.joints, template.parents
    top = leg_joints(template)

    def below(j: int) -> set[str]:
        out, stack = set(), [j]
        while stack:
            k = stack.pop()
            out.add(joints[k].name)
            stack += [c for c in range(len(joints)) if parents[c] == k]
        return out

    limbs = [below(j) for j in top]
    in_limb = set().union(*limbs) if limbs else set()
    count = 0
    for sid in project.cycles["side"].order:
        fit = project.fits.get(sid)
        if fit is None:
            continue
        outlines = bone_outlines(project, fit)
        lo = np.floor(np.min([p.min(axis=0) for p in outlines.values()], axis=0)) - 2
        hi = np.ceil(np.max([p.max(axis=0) for p in outlines.values()], axis=0)) + 2
        shape = (4 * int(hi[1] - lo[1]) + 4, 4 * int(hi[0] - lo[0]) + 4)

        def draw(names: set[str], shape=shape, lo=lo, outlines=outlines) -> np.ndarray:
            canvas = np.zeros(shape, np.uint8)
            for name in names & set(outlines):
                cv2.fillPoly(canvas, [np.round((outlines[name] - lo) * 4).astype(np.int32)], 1)
            return canvas > 0

        trunk = draw(set(outlines) - in_limb)
        for limb in limbs:
            drawn = draw(limb)
            if drawn.any() and (drawn & ~trunk).sum() < 0.3 * drawn.sum():
                count += 1
    return count


def iou_without_rider(project: Project) -> float:
    """Median fit IoU of the cycle with the rider taken out of each mask: the pixels the
    fit does not cover above the fitted back, between the tail head and the withers
    (the gallop example's masks include the rider, whom a horse skeleton cannot cover)."""
    from herdstudio.core.pose.kinematics import Placement
    from herdstudio.core.pose.posing import skeleton_xy, view_template
    from herdstudio.core.pose.render import iou, render_skeleton

    template = view_template(project, "side")
    names = [j.name for j in template.joints]
    out = []
    for sid in project.cycles["side"].order:
        fit, snap = project.fits[sid], project.snapshots[sid]
        x0, y0 = snap.bbox[:2]
        place = dict(fit.placement, tx=fit.placement["tx"] - x0, ty=fit.placement["ty"] - y0)
        drawn = render_skeleton(
            template, fit.pose, "side", Placement.from_dict(place), snap.mask.shape
        )
        xy = skeleton_xy(project, fit) - (x0, y0)
        lo, hi = sorted((xy[names.index("tailhead"), 0], xy[names.index("withers"), 0]))
        cols = np.arange(snap.mask.shape[1])
        top = np.where(drawn.any(axis=0), np.argmax(drawn, axis=0), snap.mask.shape[0])
        above = np.arange(snap.mask.shape[0])[:, None] < top[None, :]
        rider = snap.mask & ~drawn & above & ((cols >= lo) & (cols <= hi))[None, :]
        out.append(iou(snap.mask & ~rider, drawn))
    return float(np.median(out))


def measure(
    name: str, project: Project, frames: list[np.ndarray], truth: str | dict | None, extra: dict
):
    cycle = project.cycles["side"]
    closed = cycle.kind == "full"
    ious = [project.fits[s].iou for s in cycle.order if s in project.fits]
    rider = extra.get("rider", False)
    return {
        "method": name,
        "frames": len(cycle.order),
        "kind": cycle.kind,
        "body": centre_stats(frames, closed, body=True),
        "outline": centre_stats(frames, closed, body=False),
        "order": " ".join(cycle.order),
        "heading": heading_agreement(project, truth),
        "iou": float(np.median(ious)) if ious else float("nan"),
        "tucked": tucked_limbs(project),
        "left_out": left_out_reasons(project, "side"),
        "doubtful": extra.get("doubtful", {}),
        "size": frames[0].shape[1::-1],
        "seconds": extra["seconds"],
        "iou_no_rider": iou_without_rider(project) if rider else None,
    }


def contact_sheet(rows: list[tuple[str, list[np.ndarray], dict]], path: Path) -> None:
    """Rows of frames on a light checker, doubtful frames framed red, labels left."""
    cell = max(max(f.shape[0], f.shape[1]) for _, frames, _ in rows for f in frames)
    zoom = max(1, 160 // cell) if cell <= 160 else 200 / cell  # small herds up, large down
    cell = int(round(cell * zoom))
    label_w, gap = 120, 6
    n = max(len(frames) for _, frames, _ in rows)
    sheet = np.full(((cell + gap) * len(rows) + gap, label_w + (cell + gap) * n, 3), 255, np.uint8)
    for r, (label, frames, marks) in enumerate(rows):
        y = gap + r * (cell + gap)
        cv2.putText(sheet, label, (4, y + cell // 2), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1)
        for i, rgba in enumerate(frames):
            method = cv2.INTER_NEAREST if zoom >= 1 else cv2.INTER_AREA
            big = cv2.resize(rgba, None, fx=zoom, fy=zoom, interpolation=method)
            big = big[:cell, :cell]
            h, w = big.shape[:2]
            x = label_w + i * (cell + gap)
            tile = np.full((cell, cell, 3), 235, np.uint8)
            tile[(np.add.outer(np.arange(cell), np.arange(cell)) // 8) % 2 == 0] = 215
            oy, ox = (cell - h) // 2, (cell - w) // 2
            alpha = big[..., 3:].astype(np.float32) / 255
            region = tile[oy : oy + h, ox : ox + w].astype(np.float32)
            tile[oy : oy + h, ox : ox + w] = (big[..., :3] * alpha + region * (1 - alpha)).astype(
                np.uint8
            )
            cv2.line(tile, (cell // 2, 0), (cell // 2, cell - 1), (0, 160, 255), 1)
            if marks.get(i):
                cv2.rectangle(tile, (0, 0), (cell - 1, cell - 1), (220, 0, 0), 3)
            sheet[y : y + cell, x : x + cell] = tile
    cv2.imwrite(str(path), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))


def bench_one(
    label: str, source: Project | Path, truth: str | dict | None, sheets: Path | None, tmp: Path
):
    folder_new, folder_old = tmp / f"{label}-new.herd", tmp / f"{label}-old.herd"
    if isinstance(source, Path):
        shutil.copytree(source, folder_new)
        for name in ("results",):
            shutil.rmtree(folder_new / name, ignore_errors=True)
        doc = json.loads((folder_new / "project.json").read_text())
        doc["results"] = {"distances": {}, "cycles": {}, "fits": {}, "link": None}
        (folder_new / "project.json").write_text(json.dumps(doc))
    else:
        save_project(source, folder_new)
    shutil.copytree(folder_new, folder_old)
    as_baseline_project(folder_old)
    old_project, old_frames, old_extra = run_cli(
        folder_old, tmp / f"{label}-old", baseline_tree(tmp)
    )
    new_project, new_frames, new_extra = run_cli(folder_new, tmp / f"{label}-out", REPO)
    sprites = build_sprites(new_project, "side")
    new_extra["doubtful"] = dict(sprites.doubtful)
    old_extra["rider"] = new_extra["rider"] = label == "gallop"
    results = [
        measure("baseline", old_project, old_frames, truth, old_extra),
        measure("new", new_project, new_frames, truth, new_extra),
    ]
    if sheets is not None:
        order = new_project.cycles["side"].order
        marks = {i: True for i, s in enumerate(order) if s in sprites.doubtful}
        contact_sheet(
            [("baseline", old_frames, {}), ("new", new_frames, marks)], sheets / f"herd_{label}.png"
        )
    return results


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--photos", nargs="*", type=int, default=list(PHOTOS))
    parser.add_argument("--no-gallop", action="store_true")
    parser.add_argument("--sheets", type=Path, default=REPO / "benchmarks")
    args = parser.parse_args()
    if not DATA.is_dir():
        print(f"COCO herds not found at {DATA}", file=sys.stderr)
        return 1
    cores, python = os.cpu_count(), platform.python_version()
    print(f"machine: {platform.machine()}, {cores} cores (shared), python {python}")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        jobs = [(str(i), coco_project(i, PHOTOS[i][0]), PHOTOS[i][1]) for i in args.photos]
        if not args.no_gallop:
            jobs.append(("gallop", GALLOP, None))
        for label, source, truth in jobs:
            for result in bench_one(label, source, truth, args.sheets, Path(tmp)):
                rows.append((label, result))
                print_row(label, result, header=len(rows) == 1)
    print()
    for label, r in rows:
        if r["method"] == "new":
            reasons = "; ".join(f"{k}: {v}" for k, v in r["left_out"].items()) or "none"
            doubtful = "; ".join(f"{k}: {v}" for k, v in r["doubtful"].items()) or "none"
            print(f"- {label}: cycle {r['order']}; left out: {reasons}; doubtful: {doubtful}.")
    for label, r in rows:
        if r["iou_no_rider"] is not None:
            print(
                f"- {label} {r['method']}: median fit IoU without the rider {r['iou_no_rider']:.3f}"
            )
    return 0


def print_row(label: str, r: dict, *, header: bool) -> None:
    if header:
        print(
            "| photo | method | frames | body spread | body range | body jump "
            "| outline spread | outline range | outline jump "
            "| heading | median IoU | tucked legs | left out | doubtful | sprite px | s |"
        )
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    heading = "-" if r["heading"] is None else f"{100 * r['heading']:.0f}%"
    centres = " | ".join(
        f"{100 * r[part][key]:.1f}%"
        for part in ("body", "outline")
        for key in ("spread", "range", "jump")
    )
    print(
        f"| {label} | {r['method']} | {r['frames']} ({r['kind']}) | {centres} "
        f"| {heading} | {r['iou']:.3f} | {r['tucked']} "
        f"| {len(r['left_out'])} "
        f"| {len(r['doubtful'])} | {r['size'][0]}x{r['size'][1]} | {r['seconds']:.0f} |",
        flush=True,
    )


if __name__ == "__main__":
    raise SystemExit(main())

"""Real COCO herds, tuned and held out: steadiness, colours, mask pieces, against the tree before.

Usage (from the repository root; the photos live in ../shared/data/coco-herds)::

    nice python benchmarks/bench_real_herds.py [--photos 597 5992] [--quick] [--baseline TREE]

Each photo's project is built from its COCO masks, as ``import --coco`` would (one
snapshot per instance of the photo's main species, left to right; train photos from the
instances JSON, val photos from the panoptic PNG), and run through the whole pipeline
(``run_pipeline``: heading, distances, cycle, fits, sprites) in a subprocess, once with
this tree and once with the baseline tree (``git archive 7b3400f``, extracted into
``--baseline`` or a temporary folder) on PYTHONPATH, each with its own defaults. The
subprocess writes the sprites; everything is measured here with the same code:

- *spread* and *jump* of the frames' outline centre (alpha centroid) and body centre
  (silhouette trunk), as a share of the sprite width: ``bench_herd_animation.centre_stats``
  (the measure of issue 11, RESULTS.md), wrap-around included for full cycles; with each
  tree's default sizes, and with the photo's sizes (``normalize_size=False``) too; the
  animals' widths in the frames (the "pulse"), and the outline measures as a share of
  the median animal's width (a canvas grown by one big animal shrinks the others);
- *colour change* of every sprite against its cut-out (the same sprite built with tone
  matching off): CIELAB ΔE of the mean colour and of the histograms
  (``tone.color_change``), the largest over the photo's sprites; and whether the
  herd's coats differ by this tree's rule (``tone.coats_alike``);
- *mask pieces*: the largest share of a snapshot's mask outside its largest piece, the
  largest share left out of the shape distances, and how many raw Python warnings the
  run let out;
- where this tree has them: facing rows (``bench_facing.facing_rows``), left-out rows
  (``bench_left_out.left_out_rows``) and the cycle's verdict (``Cycle.quality``); the
  imports are guarded, so the script runs without them.

The hand labels (``labels-facing-view-pose.csv``) name the photos; the tuned ones
(143, 312, 520, 597, 154) and the held-out ones (5992, 7108, 144) are in separate
column groups.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
DATA = REPO.parent / "shared" / "data" / "coco-herds"
BASELINE = "7b3400f"  # main before issue 19
TUNED = (143, 312, 520, 597, 154)
HELD_OUT = (5992, 7108, 144)
QUICK = (597, 5992, -597)
TEMPLATES = {143: "goose", 520: "goose", 312: "elephant", 597: "elephant", 7108: "elephant"}
TEMPLATES |= {154: "horse", 5992: "quadruped", 144: "quadruped"}
VAL = (5992, 7108)
DEPTHS = -597
"""The id of ``at_depths``: 597's elephants pasted at seven body sizes (synthetic)."""


# --- the worker: runs with either tree on PYTHONPATH ----------------------------------


def coco_masks(image_id: int) -> tuple[Path, list[tuple[str, np.ndarray]]]:
    """The photo and its main species' masks (annotation or segment id, full-size bool)."""
    if image_id in VAL:
        return _panoptic_masks(image_id)
    from pycocotools.coco import COCO

    with open(os.devnull, "w") as quiet:
        stdout, sys.stdout = sys.stdout, quiet
        try:
            coco = COCO(str(DATA / "coco-instances" / "instances_train2017.json"))
        finally:
            sys.stdout = stdout
    info = coco.loadImgs(image_id)[0]
    anns = list(coco.loadAnns(coco.getAnnIds(imgIds=image_id, iscrowd=False)))
    cats = [a["category_id"] for a in anns if a["category_id"] != 1]
    main = max(set(cats), key=cats.count)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        masks = [
            (str(a["id"]), coco.annToMask(a).astype(bool)) for a in anns if a["category_id"] == main
        ]
    return DATA / "images" / "train2017" / info["file_name"], masks


def _panoptic_masks(image_id: int) -> tuple[Path, list[tuple[str, np.ndarray]]]:
    import cv2

    doc = json.loads((DATA / "panoptic" / "panoptic_val2017.json").read_text())
    entry = next(a for a in doc["annotations"] if a["image_id"] == image_id)
    png = cv2.imread(str(DATA / "panoptic" / "panoptic_val2017" / entry["file_name"]))
    rgb = png[..., ::-1].astype(np.int64)
    ids = rgb[..., 0] + 256 * rgb[..., 1] + 65536 * rgb[..., 2]
    things = [s for s in entry["segments_info"] if s["category_id"] <= 90 and s["category_id"] != 1]
    cats = [s["category_id"] for s in things]
    main = max(set(cats), key=cats.count)
    masks = [(str(s["id"]), ids == s["id"]) for s in things if s["category_id"] == main]
    return DATA / "images" / "val2017" / f"{image_id:012d}.jpg", masks


def at_depths(folder: Path) -> tuple[Path, list[tuple[str, np.ndarray]]]:
    """COCO 597's seven side-on elephants pasted in a row at body sizes from 2.2x down to
    0.7x (each crop with its own savanna around it): the ideal input of issue 19, a line
    of one species walking side-on with the near ones big, which the photos lack."""
    import cv2

    photo_path, masks = coco_masks(597)
    photo = cv2.imread(str(photo_path))
    boxes = []
    for ann, mask in masks:
        ys, xs = np.nonzero(mask)
        boxes.append((int(xs.min()), ann, mask, (int(ys.min()), int(ys.max()) + 1)))
    boxes.sort(key=lambda b: b[0])
    factors = np.geomspace(2.2, 0.7, len(boxes))
    tiles, out = [], []
    for factor, (x0, ann, mask, (y0, y1)) in zip(factors, boxes, strict=True):
        xs = np.nonzero(mask.any(axis=0))[0]
        x1, pad = int(xs.max()) + 1, 6
        rows = slice(max(0, y0 - pad), y1 + pad)
        cols = slice(max(0, x0 - pad), x1 + pad)
        size = (round((cols.stop - cols.start) * factor), round((rows.stop - rows.start) * factor))
        crop = cv2.resize(photo[rows, cols], size, interpolation=cv2.INTER_CUBIC)
        small = cv2.resize(mask[rows, cols].astype(np.float32), size) > 0.5
        tiles.append((crop, small, ann))
    height = max(t[0].shape[0] for t in tiles)
    canvas = np.zeros((height, sum(t[0].shape[1] for t in tiles), 3), np.uint8)
    canvas[:] = np.median(photo.reshape(-1, 3), axis=0)
    x = 0
    for crop, small, ann in tiles:
        h, w = small.shape
        canvas[height - h :, x : x + w] = crop  # feet on one ground line
        full = np.zeros(canvas.shape[:2], bool)
        full[height - h :, x : x + w] = small
        out.append((ann, full))
        x += w
    path = folder / "597-at-depths.png"
    cv2.imwrite(str(path), canvas)
    return path, out


def build_project(image_id: int, folder: Path):
    """One snapshot per mask, left to right, in a project of this tree's defaults."""
    from herdstudio.core.project.model import Project, Snapshot, View

    photo, masks = at_depths(folder) if image_id == DEPTHS else coco_masks(image_id)
    project = Project()
    template = TEMPLATES[597 if image_id == DEPTHS else image_id]
    project.views["side"] = View("side", str(photo), "side", template)
    boxes = []
    for ann, mask in masks:
        ys, xs = np.nonzero(mask)
        boxes.append(
            (int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1, ann, mask)
        )
    names = {}
    for i, (x0, y0, x1, y1, ann, mask) in enumerate(sorted(boxes, key=lambda b: b[0])):
        sid = f"a{i + 1:02d}"
        names[sid] = ann
        box = (x0, y0, x1 - x0, y1 - y0)
        project.snapshots[sid] = Snapshot(sid, "side", mask[y0:y1, x0:x1], box)
    return project, names


def pieces(project) -> dict[str, tuple[float, float]]:
    """Per snapshot: share of the mask outside its largest piece, share left out of the
    shape by this tree's ``sample_contour``."""
    import cv2

    from herdstudio.core.cut.contours import sample_contour

    out = {}
    for sid, snap in project.snapshots.items():
        total = max(int(snap.mask.sum()), 1)
        _, _, stats, _ = cv2.connectedComponentsWithStats(
            snap.mask.astype(np.uint8), connectivity=8
        )
        outside = 1.0 - float(stats[1:, cv2.CC_STAT_AREA].max()) / total
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            dropped = sample_contour(snap.mask, project.parameters.points).dropped_pixels / total
        out[sid] = (outside, dropped)
    return out


def worker(image_id: int, out: Path) -> None:
    """Build, run and save one photo's sprites (``out``.npz) and facts (``out``.json)."""
    project, names = build_project(image_id, out.parent)
    run_and_save(project, names, out)


def _size_keyword(build_sprites) -> str:
    """``build_sprites``' size switch: ``normalize_size`` (``normalize_scale`` in older trees)."""
    import inspect

    names = inspect.signature(build_sprites).parameters
    return "normalize_size" if "normalize_size" in names else "normalize_scale"


def run_and_save(project, names: dict[str, str], out: Path) -> None:
    """Run the pipeline on ``project``; save its sprites (``out``.npz) and facts (.json)."""
    from herdstudio.core.animate.sprites import build_sprites
    from herdstudio.core.order.ordering import left_out_reasons
    from herdstudio.core.pipeline import run_pipeline

    try:
        from herdstudio.core.project.disk.io import save_project
    except ImportError:  # trees before the project's disk package (7b3400f)
        from herdstudio.core.project.io import save_project

    save_project(project, out.with_suffix(".herd"))
    started = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        report = run_pipeline(project, save=False)
    seconds = time.perf_counter() - started
    cycle = project.cycles["side"]
    frames = {"default": report.sprites["side"]}
    frames["raw"] = build_sprites(project, "side", match_colors=False)
    keep_sizes = {_size_keyword(build_sprites): False}  # the photo's sizes
    frames["photo_sizes"] = build_sprites(project, "side", **keep_sizes)
    arrays = {
        f"{kind}_{i}": s.rgba for kind, sset in frames.items() for i, s in enumerate(sset.sprites)
    }
    np.savez_compressed(out.with_suffix(".npz"), **arrays)
    quality = _quality(project, cycle)
    facts = {
        "order": list(cycle.order),
        "kind": cycle.kind,
        "frames": len(cycle.order),
        "left_out": left_out_reasons(project, "side"),
        "names": names,
        "warnings": sorted({f"{w.category.__name__}: {w.message}" for w in caught}),
        "pieces": pieces(project),
        "normalize_size": project.parameters.normalize_size,
        "quality": None if quality is None else quality.verdict,
        "seconds": seconds,
        "facing": _facings(project),
    }
    out.with_suffix(".json").write_text(json.dumps(facts))


def _quality(project, cycle):
    """The cycle's verdict where the tree has one (``quality.stored_quality``), else None."""
    try:
        from herdstudio.core.order.quality import stored_quality
    except ImportError:
        return None
    return stored_quality(cycle, project.distances["side"])


def _facings(project) -> dict[str, list] | None:
    """Each snapshot's (facing called, confidence) and the herd's, where estimated."""
    heading = project.headings.get("side")
    if heading is None:
        return None
    rows = {s: [f, float(heading.confidence.get(s, 0.0))] for s, f in heading.snapshots.items()}
    return {"herd": heading.facing, "snapshots": rows}


# --- the measuring side: this tree ----------------------------------------------------


def baseline_tree(folder: Path) -> Path:
    """The baseline package and resources, extracted under ``folder`` (kept if there)."""
    from herd_data import extract_tree

    return extract_tree(BASELINE, folder)


def run_worker(
    image_id: int | str, tree: Path, out: Path, script: str = __file__
) -> tuple[dict, dict[str, list[np.ndarray]]]:
    """``script``'s worker in a subprocess with ``tree`` on PYTHONPATH; its facts, frames."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    command = [sys.executable, script, "--worker", str(image_id), "--out", str(out)]
    done = subprocess.run(command, env=env, cwd=out.parent, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{image_id} with {tree} failed:\n{done.stderr[-3000:]}")
    facts = json.loads(out.with_suffix(".json").read_text())
    frames: dict[str, list[np.ndarray]] = {}
    with np.load(out.with_suffix(".npz")) as data:
        for key in sorted(
            data.files, key=lambda k: (k.rsplit("_", 1)[0], int(k.rsplit("_", 1)[1]))
        ):
            frames.setdefault(key.rsplit("_", 1)[0], []).append(data[key])
    return facts, frames


def measure(facts: dict, frames: dict[str, list[np.ndarray]]) -> dict[str, object]:
    """The table's numbers for one photo and one tree."""
    from bench_herd_animation import centre_stats

    from herdstudio.core.animate.tone import coat_of, coats_alike, color_change

    closed = facts["kind"] == "full"
    out: dict[str, object] = {"frames": f"{facts['frames']} ({facts['kind']})"}
    for key, kind in (("default", "default"), ("photo sizes", "photo_sizes")):
        widths = [np.ptp(np.nonzero((f[..., 3] > 127).any(axis=0))[0]) + 1 for f in frames[kind]]
        out[f"animal width px, {key}"] = f"{min(widths)}-{max(widths)}"
        per_animal = frames[kind][0].shape[1] / float(np.median(widths))
        for part, body in (("outline", False), ("body", True)):
            stats = centre_stats(frames[kind], closed, body=body)
            out[f"{part} spread, {key}"] = 100 * stats["spread"]
            out[f"{part} jump, {key}"] = 100 * stats["jump"]
        stats = centre_stats(frames[kind], closed, body=False)
        out[f"outline spread / jump of the median animal's width, {key}"] = (
            f"{100 * stats['spread'] * per_animal:.1f} / {100 * stats['jump'] * per_animal:.1f}"
        )
    changes = [color_change(r, m) for r, m in zip(frames["raw"], frames["default"], strict=True)]
    out["ΔE mean colour (max)"] = max(c[0] for c in changes)
    out["ΔE histogram (max)"] = max(c[1] for c in changes)
    coats = [c for c in (coat_of(r) for r in frames["raw"]) if c is not None]
    out["coats differ"] = "no" if coats_alike(coats) else "yes"
    shares = list(facts["pieces"].values())
    out["mask outside largest piece (max %)"] = 100 * max(s[0] for s in shares)
    out["mask left out of the shape (max %)"] = 100 * max(s[1] for s in shares)
    out["raw warnings"] = len(facts["warnings"])
    out["left out"] = len(facts["left_out"])
    out["verdict"] = facts["quality"] or "-"
    out["s"] = facts["seconds"]
    return out


def optional_rows(image_id: int) -> dict[str, str]:
    """Facing and left-out numbers from the other benchmarks, where this tree has them."""
    sys.path.insert(0, str(REPO / "benchmarks"))
    out = {}
    for module, name in (("bench_facing", "facing_rows"), ("bench_left_out", "left_out_rows")):
        try:
            rows = getattr(__import__(module), name)(image_id)
        except (ImportError, AttributeError):
            continue
        out[name] = summarise(rows)
    return out


def summarise(rows: object) -> str:
    """A short text of what another benchmark's rows say (a mapping, or a list of them)."""
    if isinstance(rows, dict):
        return ", ".join(f"{k} {_fmt(v)}" for k, v in rows.items())
    if isinstance(rows, list | tuple) and rows and isinstance(rows[0], dict):
        if "positive" in rows[0] and "reason" in rows[0]:  # bench_left_out rows
            pos = [r for r in rows if r["positive"]]
            neg = [r for r in rows if r["negative"]]
            hit = sum(bool(r["reason"]) for r in pos)
            wrong = sum(bool(r["reason"]) for r in neg)
            return f"left out {hit}/{len(pos)} front/rear/fragment, {wrong}/{len(neg)} side wrongly"
        for key in ("correct", "hit", "right"):
            if key in rows[0]:
                hits = sum(bool(r[key]) for r in rows)
                return f"{hits}/{len(rows)} {key}"
        return f"{len(rows)} rows"
    return str(rows)


def _fmt(value: object) -> str:
    return f"{value:.2f}" if isinstance(value, float) else str(value)


def print_table(results: dict[int, dict[str, dict]], photos: list[int]) -> None:
    """One row per measure, one column per photo (tuned, then held out): baseline → new."""
    tuned = [p for p in photos if p in TUNED]
    held = [p for p in photos if p not in TUNED]
    columns = tuned + held
    head = [_column(p) for p in columns]
    print("| measure (baseline → new) | " + " | ".join(head) + " |")
    print("|---" * (len(columns) + 1) + "|")
    keys = list(next(iter(results.values()))["new"])
    for key in keys:
        cells = []
        for p in columns:
            old, new = results[p]["baseline"].get(key, "-"), results[p]["new"].get(key, "-")
            cells.append(f"{_cell(old)} → {_cell(new)}")
        print(f"| {key} | " + " | ".join(cells) + " |")
    extra = {p: optional_rows(p) if p != DEPTHS else {} for p in columns}
    for name in sorted({k for e in extra.values() for k in e}):
        print(f"| {name} (new) | " + " | ".join(extra[p].get(name, "-") for p in columns) + " |")


def _column(photo: int) -> str:
    if photo == DEPTHS:
        return "597 at depths (synthetic)"
    return f"{photo} (tuned)" if photo in TUNED else f"{photo} (held out)"


def _cell(value: object) -> str:
    return f"{value:.1f}" if isinstance(value, float) else str(value)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--photos", nargs="*", type=int, default=[*TUNED, *HELD_OUT, DEPTHS], help="-597: at_depths"
    )
    parser.add_argument("--quick", action="store_true", help=f"only {QUICK}")
    parser.add_argument("--baseline", type=Path, help="an extracted baseline tree to reuse")
    parser.add_argument("--worker", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker is not None:
        worker(args.worker, args.out)
        return 0
    if not DATA.is_dir():
        print(f"COCO herds not found at {DATA}", file=sys.stderr)
        return 1
    sys.path.insert(0, str(REPO))
    sys.path.insert(0, str(REPO / "benchmarks"))
    photos = list(QUICK) if args.quick else args.photos
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores (shared), "
        f"python {platform.python_version()}; baseline {args.baseline or BASELINE}"
    )
    results: dict[int, dict[str, dict]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        base = baseline_tree(args.baseline or Path(tmp) / "baseline")
        for photo in photos:
            results[photo] = {}
            for label, tree in (("baseline", base), ("new", REPO)):
                facts, frames = run_worker(photo, tree, Path(tmp) / f"{photo}-{label}")
                results[photo][label] = measure(facts, frames)
                if label == "new" and facts["warnings"]:
                    print(f"- {photo} new: warnings {facts['warnings']}")
            print(f"- {photo} done", file=sys.stderr, flush=True)
    print_table(results, photos)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

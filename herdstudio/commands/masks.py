"""Subcommands ``add``, ``import --coco`` and ``export-masks``: masks in and out of a project.

Masks cut elsewhere (photo-sized 8-bit or alpha PNGs), or a COCO instances file
(polygons and RLE, decoded by pycocotools), become snapshots through
``core.cut.accept.new_snapshot`` -- the cut panel's Accept path -- and the project is saved
atomically once, after every input was checked, so a bad input leaves it byte-identical.
``export-masks`` writes one photo-sized PNG per snapshot, or one COCO instances JSON
(RLE) that pycocotools loads back to the same masks.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from herdstudio.commands.cut import pick_view
from herdstudio.core.errors import ExportError, HerdstudioError, MaskError
from herdstudio.core.project import coco
from herdstudio.core.project.disk.atomic import atomic_write_text, finite_json

COCO_CATEGORY = {"id": 1, "name": "animal", "supercategory": "animal"}
COCO_INFO = {"description": "herdstudio export-masks"}
"""Marks a COCO file as herdstudio's, so a later export-masks may replace it."""
MASKS_MANIFEST = ".herdstudio-masks.json"
"""What export-masks wrote into a folder (apart from ``export``'s manifest)."""


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``add``, ``import`` and ``export-masks`` to the CLI."""
    add = subparsers.add_parser(
        "add",
        help="add masks cut elsewhere as snapshots",
        description="Add each MASK (a PNG the size of the view's photo: 8-bit, white = "
        "animal, or with alpha, opaque = animal) as a snapshot of the view. Nothing is "
        "added unless every mask is usable.",
    )
    add.add_argument("project", type=Path, metavar="PROJECT", help="a NAME.herd folder")
    add.add_argument("masks", nargs="+", type=Path, metavar="MASK.png", help="mask files")
    add.add_argument("--view", metavar="VIEW", help="the view (default: the first)")
    add.add_argument(
        "--name", action="append", metavar="NAME", help="snapshot name, one per mask, in order"
    )
    add.set_defaults(func=run_add)

    imp = subparsers.add_parser(
        "import",
        help="import COCO instance masks of one image as snapshots",
        description="Read a COCO instances JSON (polygons or RLE) and add the instances of "
        "one image as snapshots of the view. The image is found by --image-id, else by "
        "the file name of the view's photo.",
    )
    imp.add_argument("project", type=Path, metavar="PROJECT", help="a NAME.herd folder")
    imp.add_argument("--coco", required=True, type=Path, metavar="ANNOTATIONS.json")
    imp.add_argument("--image-id", type=int, metavar="N", help="the COCO image id")
    imp.add_argument("--category", metavar="NAME|ID", help="only this category")
    imp.add_argument("--view", metavar="VIEW", help="the view (default: the first)")
    imp.set_defaults(func=run_import)

    export = subparsers.add_parser(
        "export-masks",
        help="write every snapshot's mask (PNGs or a COCO instances JSON)",
        description="Write one photo-sized 8-bit PNG per snapshot (OUT/<view>_<id>.png), "
        "or with --format coco one COCO instances JSON (RLE masks) at OUT.",
    )
    export.add_argument("project", type=Path, metavar="PROJECT", help="a NAME.herd folder")
    export.add_argument("out", type=Path, metavar="OUT", help="a folder (png) or a file (coco)")
    export.add_argument("--format", choices=("png", "coco"), default="png")
    export.add_argument(
        "--overwrite",
        action="store_true",
        help="replace files at OUT that herdstudio did not write (default: refuse, naming them)",
    )
    export.set_defaults(func=run_export_masks)

    propose = subparsers.add_parser(
        "propose",
        help="propose boxes for the animals not cut yet",
        description="Propose boxes where other animals like the view's accepted snapshots "
        "stand (their colours and silhouettes matched at several scales; nothing over "
        "existing snapshots). Cut one with `herdstudio cut --project P --rect X,Y,W,H`.",
    )
    propose.add_argument("project", type=Path, metavar="PROJECT", help="a NAME.herd folder")
    propose.add_argument("--view", metavar="VIEW", help="the view (default: the first)")
    propose.add_argument("--json", action="store_true", help="print JSON")
    propose.set_defaults(func=run_propose)


def _photo_size(project: Any, view_id: str) -> tuple[int, int]:
    from herdstudio.core.project.disk.imageio import image_info

    info = image_info(project.image_path(view_id))
    return info.width, info.height


def _save(project: Any, snapshots: list[Any]) -> None:
    for snapshot in snapshots:
        project.snapshots[snapshot.id] = snapshot
    save_project_now(project)


def save_project_now(project: Any) -> None:
    """Save the project (atomically: a refused save leaves the folder as it was)."""
    from herdstudio.core.project.disk.io import save_project

    save_project(project)


def _add_all(project: Any, view_id: str, masks: list[tuple[np.ndarray, str]]) -> list[Any]:
    """New snapshots for ``masks`` (photo-sized bool, name), ids fresh one after another."""
    from herdstudio.core.cut.accept import new_snapshot

    made = []
    for mask, name in masks:
        snapshot = new_snapshot(project, view_id, mask, (0, 0, *mask.shape[::-1]), name=name)
        project.snapshots[snapshot.id] = snapshot  # so the next id is fresh
        made.append(snapshot)
    for snapshot in made:  # nothing is kept unless all were made
        del project.snapshots[snapshot.id]
    return made


def _print_added(project: Any, view_id: str, snapshots: list[Any]) -> None:
    from herdstudio.core.cut.accept import FlagMemo, describe_flags

    shape = _photo_size(project, view_id)[::-1]
    every = FlagMemo().flags(project.snapshots_of(view_id), shape)  # the herd's fill once
    for snapshot in snapshots:
        flags = every[snapshot.id]
        x, y, w, h = snapshot.bbox
        note = f" (check it: {describe_flags(flags)})" if flags else ""
        label = f" {snapshot.name!r}" if snapshot.name else ""
        print(f"{snapshot.id}{label}: x={x} y={y} w={w} h={h}, {int(snapshot.mask.sum())} px{note}")
    print(
        f"{project.folder}: {len(snapshots)} snapshot(s) added to view {view_id}", file=sys.stderr
    )


def run_add(args: argparse.Namespace) -> int:
    """``herdstudio add``: check every mask, then add them all and save once."""
    from herdstudio.core.project.disk.imageio import load_mask
    from herdstudio.core.project.disk.io import load_project

    project = load_project(args.project)
    view_id = pick_view(project, args.view)
    width, height = _photo_size(project, view_id)
    names = args.name or []
    if len(names) > len(args.masks):
        raise MaskError(f"{len(names)} --name for {len(args.masks)} mask(s): give one per mask")
    masks = []
    for i, path in enumerate(args.masks):
        mask = load_mask(path)
        if mask.shape != (height, width):
            raise MaskError(
                f"{path}: the mask is {mask.shape[1]}x{mask.shape[0]} but the photo of view "
                f"{view_id} is {width}x{height}; masks must be photo-sized"
            )
        masks.append((mask, names[i] if i < len(names) else ""))
    snapshots = _add_all(project, view_id, masks)
    _save(project, snapshots)
    _print_added(project, view_id, snapshots)
    return 0


def run_import(args: argparse.Namespace) -> int:
    """``herdstudio import --coco``: one image's instances as snapshots, saved once."""
    from herdstudio.core.cut.accept import new_snapshot
    from herdstudio.core.project.disk.io import load_project

    project = load_project(args.project)
    view_id = pick_view(project, args.view)
    data = coco.read_coco(args.coco)
    image = coco.find_image(data, args.coco, args.image_id, project.image_path(view_id))
    coco.check_image_size(image, args.coco, _photo_size(project, view_id), view_id)
    wanted = coco.category_ids(data, args.coco, args.category)
    found = coco.instance_masks(data, args.coco, image, wanted)
    if not found:
        raise MaskError(f"{args.coco}: image {image['id']} has no (matching) instance mask")
    snapshots = []
    for mask, bbox, name in found:
        snapshot = new_snapshot(project, view_id, mask, bbox, name=name)
        project.snapshots[snapshot.id] = snapshot  # so the next id is fresh
        snapshots.append(snapshot)
    save_project_now(project)
    _print_added(project, view_id, snapshots)
    return 0


def coco_document(project: Any) -> dict[str, Any]:
    """A COCO instances document of every snapshot (RLE masks, one image per view)."""
    from pycocotools import mask as rle

    images, annotations = [], []
    for number, view in enumerate(project.views.values(), start=1):
        width, height = _photo_size(project, view.id)
        images.append(
            {"id": number, "file_name": Path(view.image).name, "width": width, "height": height}
        )
        for snapshot in project.snapshots_of(view.id):
            full = np.zeros((height, width), np.uint8)
            x, y, w, h = snapshot.bbox
            full[y : y + h, x : x + w] = snapshot.mask
            encoded = rle.encode(np.asfortranarray(full))
            annotations.append(
                {
                    "id": len(annotations) + 1,
                    "image_id": number,
                    "category_id": COCO_CATEGORY["id"],
                    "segmentation": {
                        "size": [height, width],
                        "counts": encoded["counts"].decode("ascii"),
                    },
                    "area": int(snapshot.mask.sum()),
                    "bbox": [x, y, w, h],
                    "iscrowd": 0,
                    "herdstudio_snapshot": snapshot.id,
                    "herdstudio_name": snapshot.name,
                }
            )
    return {
        "info": COCO_INFO,
        "images": images,
        "annotations": annotations,
        "categories": [COCO_CATEGORY],
    }


def run_export_masks(args: argparse.Namespace) -> int:
    """``herdstudio export-masks``: PNGs into a folder, or one COCO JSON file."""
    from herdstudio.core.export.install import install_files
    from herdstudio.core.project.disk.atomic import encode_png
    from herdstudio.core.project.disk.io import load_project
    from herdstudio.core.project.outputs import check_output

    project = load_project(args.project)
    if not project.snapshots:
        raise MaskError(f"{args.project}: the project has no snapshots to export")
    coco = args.format == "coco"
    guard = check_output(args.out, project=project, folder=not coco)
    if coco:
        _check_coco_owner(args.out, args.overwrite)
        text = json.dumps(coco_document(project))
        try:
            atomic_write_text(args.out, text)
        except OSError as error:
            raise ExportError(f"cannot write {args.out}: {error.strerror or error}") from None
        print(f"{args.out}: {len(project.snapshots)} instance(s), COCO RLE")
        return 0
    files = {}
    for view in project.views.values():
        width, height = _photo_size(project, view.id)
        for snapshot in project.snapshots_of(view.id):
            full = np.zeros((height, width), bool)
            x, y, w, h = snapshot.bbox
            full[y : y + h, x : x + w] = snapshot.mask
            files[f"{view.id}_{snapshot.id}.png"] = encode_png(full)
    install_files(
        args.out, files, overwrite=args.overwrite, protected=guard, manifest=MASKS_MANIFEST
    )
    print(f"{args.out}: {len(project.snapshots)} mask(s) written")
    return 0


def _check_coco_owner(path: Path, overwrite: bool) -> None:
    """Refuse to replace a file at ``path`` that is not a COCO file herdstudio wrote."""
    from herdstudio.core.project.disk.safefile import load_json_file

    if overwrite or not (path.exists() or path.is_symlink()):
        return
    try:
        owner = load_json_file(path).get("info", {}).get("description")
    except (HerdstudioError, AttributeError):
        owner = None
    if path.is_symlink() or owner != COCO_INFO["description"]:
        raise ExportError(
            f"{path} was not written by herdstudio export-masks; nothing was exported. "
            "Move it away, choose another file, or allow replacing it (--overwrite)"
        )


def run_propose(args: argparse.Namespace) -> int:
    """``herdstudio propose``: boxes for the rest of the herd, best first."""
    from herdstudio.core.cut.accept import members_of
    from herdstudio.core.cut.proposals import propose_boxes
    from herdstudio.core.project.disk.imageio import load_image
    from herdstudio.core.project.disk.io import load_project

    project = load_project(args.project)
    view_id = pick_view(project, args.view)
    members = members_of(project, view_id)
    if not members:
        raise MaskError(
            f"view {view_id} has no snapshot yet: cut one animal first (herdstudio cut "
            "--project), then propose the others"
        )
    proposals = propose_boxes(load_image(project.image_path(view_id)), members)
    rows = [{"bbox": list(p.bbox), "score": round(p.score, 3)} for p in proposals]
    if args.json:
        print(finite_json({"view": view_id, "proposals": rows}, indent=2))
        return 0
    for row in rows:
        print(",".join(str(v) for v in row["bbox"]), f"score {row['score']:.2f}")
    print(f"{len(rows)} proposal(s) in view {view_id}", file=sys.stderr)
    return 0

"""Subcommand ``cut``: GrabCut one animal out of a photo, or into a project's view.

With ``--project`` the cut is herd-aware (``core.cut.herd``: the view's accepted
snapshots are background and prior) and becomes a snapshot through
``core.cut.accept`` -- the code path of the cut panel's Accept -- saved atomically.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from herdstudio.commands.args import COORD_MAX, int_in
from herdstudio.core.errors import ExportError, MaskError
from herdstudio.core.project.disk.atomic import finite_json

if TYPE_CHECKING:  # imported where used, so that `herdstudio --help` does not load OpenCV
    from herdstudio.core.cut.segmentation import CutResult
    from herdstudio.core.cut.strokes import Stroke

MAX_ITERATIONS = 100
STROKE_OPTIONS = (
    ("fg", "fg", "a sure-foreground disc (repeatable)"),
    ("bg", "bg", "a sure-background disc (repeatable)"),
    ("probable-fg", "probable_fg", "a probable-foreground disc (repeatable)"),
    ("probable-bg", "probable_bg", "a probable-background disc (repeatable)"),
)
"""(option, stroke label, help) of the stroke options."""


class _AppendStroke(argparse.Action):
    """Collect every stroke option, of whatever kind, in one list in the order typed."""

    def __init__(
        self, option_strings: list[str], dest: str, const: str | None = None, **kwargs: Any
    ) -> None:
        super().__init__(option_strings, dest, nargs=None, const=const, **kwargs)

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        strokes = [*getattr(namespace, self.dest, []), (option_string, self.const, values)]
        setattr(namespace, self.dest, strokes)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``cut`` to the CLI."""
    cut = subparsers.add_parser(
        "cut",
        help="cut one animal out of a photo with GrabCut (or into a project)",
        description="Cut the animal inside a rectangle out of a photo (GrabCut on a crop at "
        "a capped working resolution, edges refined at full resolution) and save the mask "
        "as an 8-bit PNG the size of the photo (255 = animal, 0 = background), so any "
        "image tool can use it. Coordinates are pixels of the upright photo (EXIF "
        "orientation applied) at its full size. Discs are centred on pixel X,Y (column, "
        "row) with radius R pixels and are applied in the order given, a later one "
        "painting over an earlier one. With --project instead of IMAGE the cut is made in "
        "the view's photo, herd-aware (the view's snapshots are background and prior), "
        "and added to the project as a snapshot, exactly as the cut panel's Accept does.",
    )
    cut.add_argument(
        "image", type=Path, nargs="?", metavar="IMAGE", help="the photo (not with --project)"
    )
    cut.add_argument(
        "--project",
        type=Path,
        metavar="PROJECT",
        help="cut in a view's photo of this NAME.herd folder and add the cut as a snapshot "
        "(herd-aware: accepted snapshots are background and prior); prints its id",
    )
    cut.add_argument("--view", metavar="VIEW", help="the view with --project (default: the first)")
    cut.add_argument("--name", default="", metavar="NAME", help="the new snapshot's name")
    cut.add_argument(
        "--overlay", type=Path, metavar="OUT.png", help="also write the photo with the cut drawn"
    )
    cut.add_argument("--rect", metavar="X,Y,W,H", help="the box around the animal (pixels)")
    cut.add_argument(
        "--rects",
        type=Path,
        metavar="FILE",
        help="with --project: cut every box of FILE together (one X,Y,W,H a line, or a JSON "
        "list of [x, y, w, h]); each pixel goes to one animal",
    )
    cut.add_argument(
        "--all-proposals",
        action="store_true",
        help="with --project: cut together every box 'Find similar' proposes (needs one "
        "accepted snapshot)",
    )
    for option, label, text in STROKE_OPTIONS:
        cut.add_argument(
            f"--{option}",
            action=_AppendStroke,
            default=[],
            dest="strokes",
            const=label,
            metavar="X,Y,R",
            help=text,
        )
    cut.add_argument(
        "--out", type=Path, metavar="MASK.png", help="mask to write (needed without --project)"
    )
    cut.add_argument(
        "--crop",
        action="store_true",
        help="save only the mask's bounding box (its x,y,w,h is printed) instead of a "
        "photo-sized mask",
    )
    cut.add_argument(
        "--engine",
        choices=("grabcut", "sam"),
        default="grabcut",
        help="what cuts: herd-aware GrabCut (default) or a Segment Anything model of yours "
        "(needs --model and pip install 'herdstudio[sam]'; its accuracy on herds was not "
        "measured here)",
    )
    cut.add_argument(
        "--model",
        metavar="PATH",
        help="with --engine sam: the folder of the ONNX encoder and decoder (files with "
        "'encoder' and 'decoder' in their names), or ENCODER.onnx,DECODER.onnx",
    )
    cut.add_argument("--iterations", type=int, default=5, help="GrabCut iterations (default 5)")
    cut.add_argument(
        "--max-side",
        type=int_in(16, 10_000),
        default=None,
        help="longest side of GrabCut's working image (default 300: under 0.5 s on any "
        "photo; larger is slower and rarely better)",
    )
    cut.add_argument("--json", action="store_true", help="print JSON instead of a summary")
    cut.set_defaults(func=run_cut)


def _numbers(text: str, count: int, option: str, form: str) -> tuple[float, ...]:
    """``count`` finite comma-separated numbers, or a MaskError naming the option."""
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise MaskError(f"{option} {text!r}: use {form} (numbers separated by commas)")
    if any(abs(v) > COORD_MAX for v in values):
        raise MaskError(f"{option} {text!r}: pixel values must be within ±{COORD_MAX:.0f}")
    return values


def parse_rect(text: str) -> tuple[float, float, float, float]:
    """``X,Y,W,H`` as four numbers (MaskError if malformed or empty)."""
    x, y, w, h = _numbers(text, 4, "--rect", "X,Y,W,H")
    if w <= 0 or h <= 0:
        raise MaskError(f"--rect {text!r}: width and height must be positive")
    return x, y, w, h


def parse_disc(text: str, option: str, label: str) -> Stroke:
    """``X,Y,R`` as a one-point ``Stroke`` centred on pixel (X, Y)."""
    from herdstudio.core.cut.strokes import Stroke

    x, y, radius = _numbers(text, 3, option, "X,Y,R")
    if radius <= 0:
        raise MaskError(f"{option} {text!r}: the radius R must be positive")
    return Stroke(np.array([[x + 0.5, y + 0.5]]), radius, label)


def _check_args(args: argparse.Namespace) -> int:
    """The working-resolution cap, after checking the options' combination."""
    from herdstudio.core.cut.segmentation import DEFAULT_MAX_SIDE

    if args.project is None and (args.image is None or args.out is None):
        raise MaskError("give IMAGE and --out MASK.png, or --project PROJECT")
    if args.project is not None and args.image is not None:
        raise MaskError("give either IMAGE or --project, not both (the project has the photo)")
    given = [o for o, v in (("--rect", args.rect), ("--rects", args.rects)) if v is not None]
    given += ["--all-proposals"] if args.all_proposals else []
    if len(given) != 1:
        raise MaskError("give one of --rect X,Y,W,H, --rects FILE or --all-proposals")
    if given[0] != "--rect" and (
        args.project is None or args.strokes or args.out or args.overlay or args.crop
    ):
        raise MaskError(f"{given[0]} needs --project (and takes no discs, --out or --overlay)")
    if args.engine != "grabcut" and given[0] != "--rect":
        raise MaskError(f"--engine {args.engine} cuts one --rect at a time")
    if args.model is not None and args.engine == "grabcut":
        raise MaskError("--model is for --engine sam (GrabCut needs no model file)")
    if args.rect is not None:
        parse_rect(args.rect)  # checked before any photo is loaded
    for option, label, text in args.strokes:
        parse_disc(text, option, label)
    if not 1 <= args.iterations <= MAX_ITERATIONS:
        raise MaskError(f"--iterations {args.iterations}: use 1 or more, at most {MAX_ITERATIONS}")
    max_side = DEFAULT_MAX_SIDE if args.max_side is None else args.max_side
    if max_side < 16:
        raise MaskError(f"--max-side {max_side}: use 16 or more")
    return max_side


def run_cut(args: argparse.Namespace) -> int:
    """``herdstudio cut``: load, cut, save (a PNG or a snapshot), report."""
    from herdstudio.core.cut.accept import cut_flags, new_snapshot, snapshot_flags
    from herdstudio.core.cut.segmentation import CutResult
    from herdstudio.core.cut.together import cut_one
    from herdstudio.core.project.disk.imageio import load_image, save_mask
    from herdstudio.core.project.disk.io import load_project, save_project

    max_side = _check_args(args)
    if args.rect is None:
        from herdstudio.commands.cut_batch import run_batch

        return run_batch(args, max_side)
    rect = parse_rect(args.rect)
    strokes = [parse_disc(text, option, label) for option, label, text in args.strokes]
    engine = None
    if args.engine != "grabcut":  # the model is checked before the photo is loaded
        from herdstudio.core.cut.engine import load_engine

        engine = load_engine(args.engine, args.model)
    project = view_id = None
    members, free = [], []
    if args.project is not None:
        project = load_project(args.project)
        view_id = pick_view(project, args.view)
        image = load_image(project.image_path(view_id))  # the grid the GUI cuts on
        members, free = herd_of(project, view_id)
        source = project.image_path(view_id)
    else:
        image = load_image(args.image, max_pixels=None)  # the file's own pixel grid
        source = args.image
    check_cut_outputs(args, project)
    start = time.perf_counter()
    if engine is not None:
        result, joint = engine.cut(image, rect, members=members, strokes=strokes), None
    else:
        result, joint = cut_one(
            image,
            rect,
            members=members,
            free=free,
            strokes=strokes,
            iterations=args.iterations,
            max_side=max_side,
        )
    seconds = time.perf_counter() - start
    if joint is not None and joint.animals[0] is not None:  # an earlier cut had taken it
        piece = joint.animals[0]
        result = CutResult(piece.mask, piece.bbox, result.state)
    if result.is_empty:
        raise MaskError(
            f"{source}: {'GrabCut' if engine is None else args.engine} found no animal in the "
            "rectangle; add --fg discs on it or draw the rectangle closer around it"
        )
    shape, rect = image.shape[:2], result.state.rect
    snapshot = None
    if project is not None:  # judged as the snapshot list judges it, against the view's herd
        snapshot = new_snapshot(
            project, view_id, result.mask, result.bbox, name=args.name, cut_rect=rect
        )
        flags = snapshot_flags(snapshot, shape, project.snapshots_of(view_id))
    else:
        flags = cut_flags(result.mask, result.bbox, shape, rect=rect)
    try:
        if args.out is not None:
            save_mask(args.out, result.mask if args.crop else result.full_mask())
        if args.overlay is not None:
            save_overlay(args.overlay, image, result.full_mask())
    except OSError as error:
        raise ExportError(f"cannot write: {error.strerror or error}") from None
    if snapshot is not None:
        project.snapshots[snapshot.id] = snapshot
        if joint is not None and joint.animals[0] is not None:
            give_back(project, view_id, joint)
        save_project(project)
    _report(args, image, result, seconds, flags, None if snapshot is None else snapshot.id)
    return 0


def check_cut_outputs(args: argparse.Namespace, project: Any) -> None:
    """``--out`` and ``--overlay`` checked before the cut: never the photo or the project."""
    from herdstudio.core.project.outputs import check_output

    inputs = [args.image] if args.image is not None else []
    paths = [("--out", args.out), ("--overlay", args.overlay)]
    for option, path in paths:
        if path is not None:
            check_output(path, project=project, inputs=inputs, option=option)
    if args.out is not None and args.overlay is not None:
        check_output(args.overlay, inputs=[args.out], option="--overlay")


def herd_of(project: Any, view_id: str) -> tuple[list[Any], list[int]]:
    """The view's accepted cut-outs as members, and the indices of the unlocked ones: cut
    from a rectangle and not corrected by hand (``accept.is_unlocked``); the others are
    locked."""
    from herdstudio.core.cut.accept import is_unlocked
    from herdstudio.core.cut.shape_prior import Member

    snapshots = [s for s in project.snapshots_of(view_id) if s.mask.any()]
    free = [i for i, s in enumerate(snapshots) if is_unlocked(s)]
    return [Member(s.mask, s.bbox) for s in snapshots], free


def give_back(project: Any, view_id: str, joint: Any) -> None:
    """Apply a joint cut's take-backs to the view's snapshots, and say so on stderr."""
    from dataclasses import replace

    snapshots = [s for s in project.snapshots_of(view_id) if s.mask.any()]
    for index, piece in joint.retaken.items():
        old = snapshots[index]
        project.snapshots[old.id] = replace(old, mask=piece.mask, bbox=piece.bbox)
        print(
            f"{old.id} gave back {joint.taken[index]} px to the new cut (it was cut from a "
            "rectangle; snapshots from files, drawn or corrected by hand are never changed)",
            file=sys.stderr,
        )


def pick_view(project: Any, view: str | None) -> str:
    """The view named by ``--view`` (default: the project's first), or a MaskError."""
    if view is None:
        if not project.views:
            raise MaskError(f"{project.folder}: the project has no view")
        return next(iter(project.views))
    if view not in project.views:
        raise MaskError(f"no view {view!r} in {project.folder} (views: {', '.join(project.views)})")
    return view


def save_overlay(path: Path, image: np.ndarray, mask: np.ndarray) -> None:
    """The photo with the cut tinted and outlined, as an RGB PNG (atomically)."""
    import cv2

    from herdstudio.core.project.disk.atomic import atomic_save_png

    out = np.ascontiguousarray(image[:, :, :3]).copy()
    tint = np.array([255, 64, 32], np.float32)
    out[mask] = (0.55 * out[mask] + 0.45 * tint).astype(np.uint8)
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cv2.drawContours(out, contours, -1, (255, 255, 0), max(1, round(max(out.shape) / 800)))
    atomic_save_png(path, out)


def _report(
    args: argparse.Namespace,
    image: np.ndarray,
    result: CutResult,
    seconds: float,
    flags: tuple[str, ...],
    snapshot_id: str | None,
) -> None:
    """Print what was written (one line, or JSON with ``--json``)."""
    from herdstudio.core.cut.accept import count_pieces, describe_flags

    height, width = image.shape[:2]
    summary = {
        "image": str(args.image) if args.image is not None else None,
        "size": [width, height],
        "out": str(args.out) if args.out is not None else None,
        "cropped": bool(args.crop),
        "bbox": list(result.bbox),
        "rect": list(result.state.rect),
        "area": int(result.mask.sum()),
        "pieces": count_pieces(result.mask),
        "flags": list(flags),
        "seconds": round(seconds, 3),
    }
    if snapshot_id is not None:
        summary = {"id": snapshot_id, "project": str(args.project), **summary}
    if args.json:
        print(finite_json(summary, indent=2))
        return
    x, y, w, h = result.bbox
    warning = f" (check it: {describe_flags(flags)})" if flags else ""
    if snapshot_id is not None:
        print(snapshot_id)  # alone on stdout, for scripts: id=$(herdstudio cut ...)
        print(
            f"{args.project}: added {snapshot_id} at x={x} y={y} w={w} h={h}, "
            f"{summary['area']} px, cut in {seconds:.2f} s{warning}",
            file=sys.stderr,
        )
        return
    shape = f"{w}x{h} (the bbox)" if args.crop else f"{width}x{height}"
    print(
        f"{args.out}: {shape} mask, animal at x={x} y={y} w={w} h={h}, "
        f"{summary['area']} px, cut in {seconds:.2f} s{warning}"
    )

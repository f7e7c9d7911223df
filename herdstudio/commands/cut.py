"""Subcommand ``cut``: GrabCut one animal out of a photo from a rectangle and strokes."""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from herdstudio.commands.args import COORD_MAX, int_in
from herdstudio.core.errors import ExportError, MaskError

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
        help="cut one animal out of a photo with GrabCut",
        description="Cut the animal inside a rectangle out of a photo (GrabCut on a crop at "
        "a capped working resolution, edges refined at full resolution) and save the mask "
        "as an 8-bit PNG the size of the photo (255 = animal, 0 = background), so any "
        "image tool can use it. Coordinates are pixels of the upright photo (EXIF "
        "orientation applied) at its full size. Discs are centred on pixel X,Y (column, "
        "row) with radius R pixels and are applied in the order given, a later one "
        "painting over an earlier one.",
    )
    cut.add_argument("image", type=Path, metavar="IMAGE", help="the photo")
    cut.add_argument(
        "--rect", required=True, metavar="X,Y,W,H", help="the box around the animal (pixels)"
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
    cut.add_argument("--out", required=True, type=Path, metavar="MASK.png", help="mask to write")
    cut.add_argument(
        "--crop",
        action="store_true",
        help="save only the mask's bounding box (its x,y,w,h is printed) instead of a "
        "photo-sized mask",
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


def run_cut(args: argparse.Namespace) -> int:
    """``herdstudio cut``: load, cut, save, report."""
    from herdstudio.core.cut.segmentation import DEFAULT_MAX_SIDE, grabcut
    from herdstudio.core.project.imageio import load_image, save_mask

    rect = parse_rect(args.rect)
    strokes = [parse_disc(text, option, label) for option, label, text in args.strokes]
    if not 1 <= args.iterations <= MAX_ITERATIONS:
        raise MaskError(f"--iterations {args.iterations}: use 1 or more, at most {MAX_ITERATIONS}")
    max_side = DEFAULT_MAX_SIDE if args.max_side is None else args.max_side
    if max_side < 16:
        raise MaskError(f"--max-side {max_side}: use 16 or more")
    image = load_image(args.image, max_pixels=None)  # the file's own pixel grid
    start = time.perf_counter()
    result = grabcut(image, rect, strokes=strokes, iterations=args.iterations, max_side=max_side)
    seconds = time.perf_counter() - start
    if result.is_empty:
        raise MaskError(
            f"{args.image}: GrabCut found no animal in the rectangle; add --fg discs on it "
            "or draw the rectangle closer around it"
        )
    mask = result.mask if args.crop else result.full_mask()
    try:
        save_mask(args.out, mask)
    except OSError as error:
        raise ExportError(f"cannot write {args.out}: {error.strerror or error}") from None
    _report(args, image, result, seconds)
    return 0


def _report(args: argparse.Namespace, image: np.ndarray, result: CutResult, seconds: float) -> None:
    """Print what was written (one line, or JSON with ``--json``)."""
    height, width = image.shape[:2]
    summary = {
        "image": str(args.image),
        "size": [width, height],
        "out": str(args.out),
        "cropped": bool(args.crop),
        "bbox": list(result.bbox),
        "area": int(result.mask.sum()),
        "seconds": round(seconds, 3),
    }
    if args.json:
        print(json.dumps(summary, indent=2))
        return
    x, y, w, h = result.bbox
    shape = f"{w}x{h} (the bbox)" if args.crop else f"{width}x{height}"
    print(
        f"{args.out}: {shape} mask, animal at x={x} y={y} w={w} h={h}, "
        f"{summary['area']} px, cut in {seconds:.2f} s"
    )

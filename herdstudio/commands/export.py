"""Subcommands ``run`` (the whole pipeline, then an optional export) and ``export``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from herdstudio.commands.args import FPS, SPEED, float_in, int_in
from herdstudio.commands.ordering import reported_warnings
from herdstudio.core.animate.inbetweens import MAX_INBETWEENS
from herdstudio.core.animate.playback import INBETWEENS, PLAY_MODES
from herdstudio.core.errors import OrderingError
from herdstudio.core.export.folder import FORMATS, ExportResult, export_project, parse_formats
from herdstudio.core.export.readable import RESAMPLES
from herdstudio.core.project.disk.io import load_project
from herdstudio.core.project.outputs import check_output

FORMAT_HELP = (
    f"formats to write, comma- or space-separated: {', '.join(FORMATS)} (default: all); "
    "bvh is the fitted skeleton's motion (motion.bvh; two linked views: composed 3-D)"
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``run`` and ``export`` to the CLI."""
    run = subparsers.add_parser(
        "run",
        help="compute what is missing or stale (distances, cycle, fits, link, sprites)",
        description="Bring every result of a project up to date: shape distances, the "
        "motion cycle, a skeleton fit per snapshot, the link of two views, and the "
        "sprites. Results whose inputs did not change are reused; the project is saved. "
        "With --export, the animation is exported too.",
    )
    run.add_argument("project", type=Path, metavar="PROJECT", help="a NAME.herd folder")
    run.add_argument("--export", type=Path, metavar="OUT", help="export into this folder")
    run.add_argument("--force", action="store_true", help="recompute every result")
    _export_options(run)
    run.set_defaults(func=run_run)

    export = subparsers.add_parser(
        "export",
        help="export the animation (sprite sheet, frames, previews, player, poses, Godot)",
        description="Write the project's animation into OUT: sprites.png + sprites.json "
        "(Aseprite JSON, loads in Phaser), frames/<view>_<NN>.png, preview.gif, "
        "preview.apng, player.html, poses.json and sprites.tres (Godot). Other files in "
        "OUT are kept; a previous export is replaced.",
    )
    export.add_argument("project", type=Path, metavar="PROJECT", help="a NAME.herd folder")
    export.add_argument("out", type=Path, metavar="OUT", help="the export folder")
    _export_options(export)
    export.set_defaults(func=run_export)


def _export_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--formats", nargs="+", metavar="FORMAT", help=FORMAT_HELP)
    parser.add_argument("--fps", type=FPS, help="frames per second (default: the project's)")
    parser.add_argument("--speed", type=SPEED, default=1.0, help="playback speed (default 1)")
    parser.add_argument("--mode", choices=PLAY_MODES, default="auto", help="play mode")
    parser.add_argument(
        "--inbetween",
        choices=INBETWEENS,
        default="none",
        help="add in-between frames by cross-dissolve or morph (default none)",
    )
    parser.add_argument(
        "--inbetweens",
        type=int_in(1, MAX_INBETWEENS),
        default=1,
        metavar="N",
        help="in-betweens per step with --inbetween (default 1)",
    )
    parser.add_argument(
        "--overwrite",
        action="store_true",
        help="replace files in OUT that herdstudio did not write (default: refuse, naming them)",
    )
    readable = parser.add_argument_group("readable output")
    readable.add_argument(
        "--scale",
        type=float_in(0.05, 64.0),
        metavar="S",
        help="scale every frame by S (default: none)",
    )
    readable.add_argument(
        "--resample",
        choices=RESAMPLES,
        default="nearest",
        help="nearest (pixel art; use an integer --scale) or smooth (default nearest)",
    )
    readable.add_argument(
        "--min-height",
        type=int_in(1, 16384),
        metavar="H",
        help="scale small herds up so the frames are at least H px tall",
    )
    readable.add_argument(
        "--padding",
        type=int_in(0, 4096),
        default=0,
        metavar="P",
        help="transparent pixels around frames",
    )
    readable.add_argument(
        "--trim", action="store_true", help="crop the frames to the animals (one box per view)"
    )
    sizes = readable.add_mutually_exclusive_group()
    sizes.add_argument(
        "--normalize-size",
        action="store_true",
        default=None,
        help="scale every animal to the cycle's median body length, one individual's size "
        "(the default of new projects)",
    )
    sizes.add_argument(
        "--photo-sizes",
        dest="normalize_size",
        action="store_false",
        help="keep the animals' relative sizes in the photo (a near animal stays bigger, "
        "a calf stays a calf)",
    )
    readable.add_argument(
        "--no-match-colours",
        "--no-match-colors",
        dest="match_colors",
        action="store_false",
        default=None,
        help="keep each frame's own tone (default: matched across the cycle where it differs)",
    )


class StderrProgress:
    """Progress on stderr: a live percentage on a terminal, else nothing between lines."""

    def __init__(self) -> None:
        self.tty = sys.stderr.isatty()
        self.last = 0.0

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        if self.tty and total and (now - self.last > 0.1 or done == total):
            self.last = now
            print(f"\r  {100 * done / total:5.1f}%", end="", file=sys.stderr, flush=True)

    def line(self, text: str) -> None:
        print(("\r" if self.tty else "") + text + (" " * 8 if self.tty else ""), file=sys.stderr)


def run_run(args: argparse.Namespace) -> int:
    """``herdstudio run``: the pipeline with progress on stderr, a summary on stdout."""
    from herdstudio.core.pipeline import is_current, run_pipeline

    formats = _formats(args) if args.export else None
    project = load_project(args.project)
    if not project.snapshots:
        raise OrderingError(
            f"{args.project} has no snapshots: cut the animals out first (herdstudio gui, "
            "herdstudio cut --project, herdstudio add or herdstudio import --coco)"
        )
    if args.export:  # refused before the pipeline runs, not after
        check_output(args.export, project=project, option="--export", folder=True)
    progress = StderrProgress()
    with reported_warnings("run"):
        report = run_pipeline(project, progress=progress, force=args.force, log=progress.line)
    print(f"pipeline: {args.project} in {report.seconds:.1f} s")
    for line in report.summary():
        print(f"  {line}")
    print(f"  saved: {report.saved}" if report.saved else "  nothing changed: not saved")
    if args.export:
        with reported_warnings("run"):
            result = export_project(
                project,
                args.export,
                formats=formats,
                progress=progress,
                sprite_sets=report.sprites,
                link_current=is_current(project, "link"),
                **_timing(args),
            )
        _print_export(result)
    return 0


def run_export(args: argparse.Namespace) -> int:
    """``herdstudio export``: export the project as it is (stale results are named)."""
    from herdstudio.core.pipeline import is_current, stale_results

    formats = _formats(args)
    project = load_project(args.project)
    stale = stale_results(project)
    for line in stale:
        print(f"herdstudio export: warning: {line}", file=sys.stderr)
    if stale:
        print("herdstudio export: run `herdstudio run PROJECT` to update them", file=sys.stderr)
    with reported_warnings("export"):
        result = export_project(
            project,
            args.out,
            formats=formats,
            progress=StderrProgress(),
            link_current=is_current(project, "link"),
            **_timing(args),
        )
    _print_export(result)
    return 0


def _formats(args: argparse.Namespace) -> tuple[str, ...]:
    """``--formats gif,sheet`` or ``--formats gif sheet`` (or both mixed) as format names."""
    return parse_formats(" ".join(args.formats) if args.formats else None)


def _timing(args: argparse.Namespace) -> dict:
    readable = {
        "scale": args.scale,
        "resample": args.resample,
        "min_height": args.min_height,
        "padding": args.padding,
        "trim": args.trim,
    }
    return {
        "fps": args.fps,
        "speed": args.speed,
        "mode": args.mode,
        "inbetween": args.inbetween,
        "inbetweens": args.inbetweens,
        "overwrite": args.overwrite,
        "readable": readable,
        "match_colors": args.match_colors,
        "normalize_size": args.normalize_size,
    }


def _print_export(result: ExportResult) -> None:
    if sys.stderr.isatty():
        print("\r" + " " * 12 + "\r", end="", file=sys.stderr)
    views = ", ".join(result.views)
    print(
        f"exported {len(result.files)} files ({views}) to {result.folder} in {result.seconds:.1f} s"
    )
    for name in _grouped(result.files):
        print(f"  {name}")
    for path in result.removed:
        print(f"  removed old {path}")
    for note in result.notes:
        print(f"  note: {note}")


def _grouped(files: tuple[str, ...]) -> list[str]:
    """File names with the frame sequence folded into one line."""
    frames = [f for f in files if f.startswith("frames/")]
    rest = [f for f in files if not f.startswith("frames/")]
    return rest + ([f"frames/ ({len(frames)} PNG files)"] if frames else [])

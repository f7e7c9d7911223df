"""Subcommands ``new`` (a project from one or more photos) and ``info`` (check and summarize)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from herdstudio.core import pipeline
from herdstudio.core.errors import HerdstudioError, MaskError, ProjectFileError, printable
from herdstudio.core.order.ordering import left_out_and_flagged
from herdstudio.core.order.quality import stored_quality
from herdstudio.core.pose.facing_text import facing_lines
from herdstudio.core.project.disk.imageio import image_info
from herdstudio.core.project.disk.io import load_project, new_project, save_project
from herdstudio.core.project.disk.lock import LOCK_FILE
from herdstudio.core.project.holds import DEFAULT_HOLD, frame_holds
from herdstudio.core.project.model import Project, Snapshot


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``new`` and ``info`` to the CLI."""
    new = subparsers.add_parser(
        "new",
        help="create a project folder from one photo per view",
        description="Create a project folder (NAME.herd) holding copies of the photos, one "
        "view per photo. Cut the animals out next with `herdstudio gui` or `herdstudio cut`.",
    )
    new.add_argument("photos", nargs="+", metavar="PHOTO", help="one photo per view")
    new.add_argument(
        "--out",
        required=True,
        type=Path,
        metavar="NAME.herd",
        help="the project folder to create (must not exist or be empty)",
    )
    new.add_argument(
        "--axis",
        action="append",
        metavar="AXIS",
        help="view axis of each photo, in order: side, top, front, x,y,z or an angle in "
        "degrees about the vertical (0 side, 90 front, -90 rear, e.g. 45 for a front "
        "three-quarter view; default: side, top, front)",
    )
    new.add_argument(
        "--template",
        action="append",
        metavar="NAME",
        help="skeleton template: one for all photos or one per photo "
        "(a built-in name or a .json file; default quadruped)",
    )
    new.set_defaults(func=run_new)

    info = subparsers.add_parser(
        "info",
        help="validate a project and summarize it",
        description="Load a project (validating every field and file) and print its views, "
        "snapshots and computed results, with whether each result is stale.",
    )
    info.add_argument("project", type=Path, metavar="PROJECT", help="a NAME.herd folder")
    info.set_defaults(func=run_info)


def run_new(args: argparse.Namespace) -> int:
    """``herdstudio new``: build the project, refuse to overwrite, save it."""
    out: Path = args.out
    if out.exists() and (not out.is_dir() or any(p.name != LOCK_FILE for p in out.iterdir())):
        raise ProjectFileError(
            "already exists and is not empty; choose another name", file=str(out)
        )
    templates = args.template
    if templates is not None and len(templates) == 1:
        templates = templates[0]
    for photo in args.photos[1:]:
        refuse_mask(Path(photo), args.photos[0])
    axes = args.axis and [angle_axis(a) for a in args.axis]
    project = new_project(args.photos, axes=axes, templates=templates)
    _warn_unknown_templates(project)
    save_project(project, out)
    print(f"created {out}")
    for view in project.views.values():
        info = image_info(project.image_path(view.id))
        print(
            f"  view {view.id}: {view.image} ({info.width}x{info.height}), axis "
            f"{_axis(view.axis)}, template {view.template}"
        )
    print(f"next: herdstudio gui {out}")
    return 0


def angle_axis(text: str) -> str | tuple[float, float, float]:
    """An ``--axis`` angle (``45``, ``-45deg``) as its horizontal vector; other text as given."""
    from herdstudio.commands.fitting import parse_degrees
    from herdstudio.core.pose.view_axes import axis_about_vertical

    degrees = parse_degrees(text)
    return text if degrees is None else axis_about_vertical(degrees)


def _warn_unknown_templates(project: Project) -> None:
    """A template name that is neither built in nor a file: fitting will fail until changed."""
    from herdstudio.core.pose.template_json import builtin_templates
    from herdstudio.core.project.check import is_template_path

    known = builtin_templates()
    for view in project.views.values():
        if not is_template_path(view.template) and view.template not in known:
            print(
                f"herdstudio new: warning: view {view.id}: template {view.template!r} is not "
                f"built in ({', '.join(known)}) nor a .json file; fitting needs one of them",
                file=sys.stderr,
            )


def refuse_mask(photo: Path, first: str) -> None:
    """A ``MaskError`` when a later photo holds a mask (binary or alpha-only), not a view."""
    from herdstudio.core.cut.accept import looks_like_mask
    from herdstudio.core.project.disk.imageio import load_image

    if looks_like_mask(load_image(photo, max_pixels=4_000_000)):
        raise MaskError(
            f"{photo} looks like a mask (only two levels, or only alpha), not a photo of "
            f"another view: create the project from {first}, then "
            f"`herdstudio add PROJECT {photo}`"
        )


def run_info(args: argparse.Namespace) -> int:
    """``herdstudio info``: load (which validates) and print a summary."""
    project = load_project(args.project)
    for line in summarize(project):
        print(printable(line))  # a name with a newline cannot forge a line
    for warning in damaged_photos(project):
        print(f"herdstudio info: warning: {printable(warning)}", file=sys.stderr)
    return 0


def damaged_photos(project: Project) -> list[str]:
    """Photos whose header reads but whose pixels do not decode (a truncated JPEG, say).

    Loading checks headers only; ``info`` validates, so it decodes each photo too.
    """
    from herdstudio.core.project.disk.imageio import load_image

    found = []
    for view in project.views.values():
        try:
            load_image(project.image_path(view.id))
        except HerdstudioError as error:
            found.append(f"view {view.id}: {error}; cutting and sprites will fail")
    return found


def summarize(project: Project) -> list[str]:
    """Human-readable lines describing a loaded project."""
    lines = [
        f"{project.folder}: {len(project.views)} view(s), {len(project.snapshots)} snapshot(s)"
    ]
    for view in project.views.values():
        snaps = project.snapshots_of(view.id)
        excluded = sum(s.excluded for s in snaps)
        info = image_info(project.image_path(view.id))
        reduced = f", loaded at 1/{info.factor}" if info.factor > 1 else ""
        lines.append(
            f"  view {view.id}: {view.image} {info.width}x{info.height}{reduced}, axis "
            f"{_axis(view.axis)}, template {view.template}, {len(snaps)} snapshot(s)"
            + (f" ({excluded} excluded)" if excluded else "")
        )
        lines += _flag_lines(snaps, (info.height, info.width))
    state = _states(project)
    for view_id, distances in project.distances.items():
        lines.append(
            f"  distances {view_id}: {len(distances.snapshot_ids)} snapshots, "
            f"{state['distances', view_id]}"
        )
    for view_id, cycle in project.cycles.items():
        lines.append(
            f"  cycle {view_id}: {cycle.kind}, {len(cycle.order)} frames, cost "
            f"{cycle.cost:.4g}, {state['cycle', view_id]}"
        )
        left_out, flagged = left_out_and_flagged(project, view_id)
        lines += [f"    left out {s}: {why}" for s, why in left_out.items()]
        lines += [f"    flagged {s}: {why}" for s, why in flagged.items()]
        quality = stored_quality(cycle, project.distances.get(view_id))
        lines += [f"    quality: {quality.text}"] if quality is not None else []
        lines += _hold_lines(project, cycle.order)
    for view_id, heading in project.headings.items():
        flipped = [s.id for s in project.snapshots_of(view_id) if s.flipped]
        lines.append(
            f"  heading {view_id}: the herd faces {heading.facing}"
            + (f"; flipped to match: {', '.join(flipped)}" if flipped else "")
        )
        lines += [f"    {line}" for line in facing_lines(project, view_id)]
    if project.fits:
        states = [state["fit", sid] for sid in project.fits]
        counts = ", ".join(f"{states.count(s)} {s}" for s in sorted(set(states)))
        lines.append(
            f"  fits: {len(project.fits)} of {len(project.snapshots)} snapshots ({counts})"
        )
    if project.link is not None:
        link = project.link
        lines.append(
            f"  link {link.views[0]}+{link.views[1]}: shift {link.shift}"
            f"{', reversed' if link.reversed else ''}, "
            f"{state['link', '+'.join(link.views)]}"
        )
    if not (project.distances or project.cycles or project.fits or project.link):
        lines.append("  no results computed yet")
    return lines


def _flag_lines(snapshots: list[Snapshot], image_shape: tuple[int, int]) -> list[str]:
    """``    check ID: why`` for each snapshot the cut panel's list badges (same rule)."""
    from herdstudio.core.cut.accept import FlagMemo, describe_flags

    flags = FlagMemo().flags(snapshots, image_shape)
    return [f"    check {sid}: {describe_flags(f)}" for sid, f in flags.items() if f]


def _states(project: Project) -> dict[tuple[str, str], str]:
    """``pipeline.status`` of every stored result, by ``(step, key)``."""
    stored = {"distances": project.distances, "cycle": project.cycles, "fit": project.fits}
    entries = [
        e for step, keys in stored.items() for e in pipeline.status(project, [step], keys=keys)
    ]
    entries += pipeline.status(project, ["link"])
    return {(e.step, e.key): e.state for e in entries}


def _hold_lines(project: Project, order: tuple[str, ...]) -> list[str]:
    """The cycle's held frames (a hold other than 1 frame step), with their ms at the fps."""
    step_ms = 1000.0 / project.parameters.fps
    held = [
        f"{sid} ×{hold:g} ({hold * step_ms:.0f} ms)"
        for sid, hold in zip(order, frame_holds(project, order), strict=True)
        if hold != DEFAULT_HOLD
    ]
    return [f"    held: {', '.join(held)}"] if held else []


def _axis(axis: str | tuple[float, float, float]) -> str:
    return axis if isinstance(axis, str) else ",".join(f"{v:g}" for v in axis)

"""Subcommands ``fit`` (a template skeleton on one mask) and ``link`` (sync two views)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from herdstudio.commands.args import SEED, check_output_file, int_in
from herdstudio.core.errors import FitError, LinkError, TemplateError
from herdstudio.core.pose.linking import METHODS
from herdstudio.core.project.check import is_template_path, template_problem
from herdstudio.core.project.disk.atomic import finite_json
from herdstudio.core.project.model import NAMED_AXES, PARAMETER_CHOICES, Project, ViewAxis


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``fit`` and ``link`` to the CLI."""
    fit = subparsers.add_parser(
        "fit",
        help="fit a template skeleton to one silhouette mask",
        description="Fit a template skeleton to a silhouette (a PNG whose alpha, or gray "
        "level, above 127 is the animal) and print the IoU, the pose (a unit quaternion "
        "w, x, y, z per joint) and the placement (tx, ty in the mask's pixels, scale, flip).",
    )
    fit.add_argument("mask", type=Path, metavar="MASK", help="the silhouette image")
    fit.add_argument(
        "--template",
        required=True,
        metavar="NAME|FILE.json",
        help="a built-in template (dog, goose, elephant, horse, quadruped) or a template file",
    )
    fit.add_argument(
        "--view",
        default="side",
        metavar="AXIS",
        help="side, top, front, x,y,z or an angle in degrees about the vertical (0 side, "
        "90 front, -90 rear): the direction from the animal to the camera (default: side)",
    )
    fit.add_argument("--method", choices=PARAMETER_CHOICES["fit_method"], default="default")
    fit.add_argument(
        "--budget", type=int_in(10, 10_000_000), default=None, help="IoU evaluations (default 4000)"
    )
    fit.add_argument("--seed", type=SEED, default=0, help="random seed (default 0)")
    fit.add_argument("--overlay", type=Path, metavar="OUT.png", help="also save an overlay image")
    fit.add_argument("--json", action="store_true", help="print JSON instead of a summary")
    fit.set_defaults(func=run_fit)

    link = subparsers.add_parser(
        "link",
        help="link the motion cycles of a project's two views",
        description="Fit the skeletons the two views' cycles still lack (or whose inputs "
        "changed; hand-corrected fits are kept), link the cycles and save the project. "
        "The link compares the joint positions both views see (along the cross product of "
        "the two view axes) over every shift in both directions; for (nearly) parallel "
        "axes it falls back to the report's Eq. 7-8 on the fits' quaternions.",
    )
    link.add_argument("project", type=Path, metavar="PROJECT", help="the project folder")
    link.add_argument(
        "--method",
        choices=METHODS,
        default="auto",
        help="auto (default: shared, or report for parallel axes), shared (joint positions "
        "both views see) or report (Eq. 8 on the quaternions)",
    )
    link.add_argument("--json", action="store_true", help="print JSON instead of a summary")
    link.set_defaults(func=run_link)


def parse_degrees(text: str) -> float | None:
    """``30``, ``-45deg`` or ``120°`` as degrees about the vertical; None if not an angle."""
    stripped = text.strip().lower().removesuffix("deg").removesuffix("°").strip()
    try:
        value = float(stripped)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def parse_view(text: str) -> ViewAxis:
    """``side``/``top``/``front``, ``x,y,z`` or an angle about the vertical (FitError if bad)."""
    from herdstudio.core.pose.view_axes import axis_about_vertical

    if text in NAMED_AXES:
        return text
    degrees = parse_degrees(text)
    if degrees is not None:
        return axis_about_vertical(degrees)
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise FitError(
            f"--view {text!r}: use side, top, front, three numbers x,y,z or an angle in "
            "degrees about the vertical (0 side, 90 front, -90 rear)"
        )
    return values  # type: ignore[return-value]


def run_fit(args: argparse.Namespace) -> int:
    """``herdstudio fit``: fit, print, and optionally save an overlay."""
    from herdstudio.core.pose.fitting import DEFAULT_BUDGET, fit_pose
    from herdstudio.core.pose.template_json import load_template
    from herdstudio.core.pose.view_axes import view_axis_vector
    from herdstudio.core.project.disk.imageio import load_mask
    from herdstudio.core.project.disk.safefile import load_json_file

    axis = parse_view(args.view)
    view_axis_vector(axis)  # a zero vector fails here, before any file is read
    if args.overlay:
        inputs = [args.mask] + ([args.template] if is_template_path(args.template) else [])
        check_output_file(args.overlay, "--overlay", inputs=inputs)
    if is_template_path(args.template):  # bounded, regular, well-nested before parsing
        problem = template_problem(
            load_json_file(args.template, what="template file", error=TemplateError)
        )
        if problem:
            raise TemplateError(f"template file {args.template} {problem}")
    template = load_template(args.template)
    mask = load_mask(args.mask)
    result = fit_pose(
        template,
        mask,
        axis=axis,
        method=args.method,
        budget=DEFAULT_BUDGET if args.budget is None else args.budget,
        rng=args.seed,
    )
    if args.overlay:
        _save_overlay(args.overlay, template, mask, axis, result)
    report = {
        "iou": round(result.iou, 6),
        "pose": {name: [round(c, 8) for c in q] for name, q in result.pose.items()},
        "placement": {
            "tx": round(result.placement.tx, 4),
            "ty": round(result.placement.ty, 4),
            "scale": round(result.placement.scale, 6),
            "flip": result.placement.flip,
        },
        "template": template.name,
        "view": axis if isinstance(axis, str) else list(axis),
        "evaluations": result.evaluations,
    }
    if args.json:
        print(finite_json(report, indent=2))
    else:
        bent = {n: a for n, a in result.angles.items() if abs(a) >= 1.0}
        print(f"{args.mask}: template {template.name}, view {args.view}, IoU {result.iou:.3f}")
        print(f"placement: {report['placement']}")
        print(
            "joint angles (deg, in the picture plane, from rest): "
            + (", ".join(f"{n} {a:+.0f}" for n, a in bent.items()) or "all at rest")
        )
    return 0


def _save_overlay(path: Path, template, mask: np.ndarray, axis: ViewAxis, result) -> None:
    """The mask in gray, the drawn skeleton green where it matches, red where it does not."""
    import cv2

    from herdstudio.core.pose.kinematics import skeleton_2d
    from herdstudio.core.pose.render import render_skeleton
    from herdstudio.core.project.disk.atomic import atomic_save_png

    drawn = render_skeleton(template, result.pose, axis, result.placement, mask.shape)
    image = np.zeros((*mask.shape, 3), np.uint8)
    image[mask] = (110, 110, 110)
    image[drawn & mask] = (90, 200, 90)
    image[drawn & ~mask] = (210, 70, 70)
    points = result.placement.apply(skeleton_2d(template, result.pose, axis))
    for j, parent in enumerate(template.parents):
        if parent >= 0:
            a, b = np.rint(points[[parent, j]]).astype(int)
            cv2.line(image, tuple(int(v) for v in a), tuple(int(v) for v in b), (255, 230, 0), 1)
    atomic_save_png(path, image)


def run_link(args: argparse.Namespace) -> int:
    """``herdstudio link``: fit what is missing or stale, link, save."""
    from herdstudio.core.export.link_json import poses_link
    from herdstudio.core.pipeline import run_pipeline
    from herdstudio.core.pose import link_step
    from herdstudio.core.project.disk.io import load_project

    project = load_project(args.project)
    views = [v for v in project.views if v in project.cycles]
    if len(views) != 2:
        link_step.compute_link(project)  # raises the LinkError that says what is missing
        raise LinkError("linking needs exactly two views with a motion cycle")
    report = run_pipeline(project, ("fit", "link"), views=views, sprites=False)
    fitted = [r.key for r in report.records if r.step == "fit" and r.action == "computed"]
    _relink_by_method(project, views, args.method)
    link = project.link
    summary = {
        "views": list(link.views),
        "shift": link.shift,
        "reversed": link.reversed,
        "cost": link.costs[link.shift],
        "length": len(link.pairs),
        "direction": "reversed" if link.reversed else "forward",
        "confidence": link.confidence,
        "ambiguous": link.ambiguous,
        "method": link.method,
        "compared_along": poses_link(project)["compared_along"],
        "costs": {"forward": list(link.costs_forward), "reversed": list(link.costs_reversed)},
        "fitted": fitted,
        "iou": {
            sid: round(project.fits[sid].iou, 4) for v in views for sid in project.cycles[v].order
        },
    }
    if args.json:
        print(finite_json(summary, indent=2))
    else:
        direction = "reversed" if link.reversed else "same direction"
        print(
            f"{args.project}: linked {link.views[0]} and {link.views[1]} over {len(link.pairs)} "
            f"frames: shift {link.shift}, {direction}, cost {summary['cost']:.3f} "
            f"({link.method}, confidence {link.confidence or 0.0:.2f})"
            + (f"; fitted {len(fitted)} snapshot(s)" if fitted else "")
        )
        if link.ambiguous:
            print(
                "warning: the link is ambiguous (another shift or direction fits almost as "
                "well); check it in the GUI's link plot or pick the frames by hand"
            )
    return 0


def _relink_by_method(project: Project, views: list[str], method: str) -> None:
    """Link again (and save) when the stored link used another method than ``method``.

    ``ensure`` keeps the link fresh; this only honours the method asked for on the command
    line (``auto`` resolves to ``shared`` unless the two views' axes are nearly parallel).
    """
    from herdstudio.core.pose import link_step
    from herdstudio.core.pose.linking_shared import shared_direction
    from herdstudio.core.project.disk.io import save_project

    wanted = method
    if method == "auto":
        axes = [project.views[v].axis for v in views]
        wanted = "report" if shared_direction(axes[0], axes[1]) is None else "shared"
    if project.link is not None and project.link.method != wanted:
        project.link = link_step.compute_link(project, method=method)
        save_project(project)

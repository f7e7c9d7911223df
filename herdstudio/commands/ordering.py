"""Subcommands ``distances`` (the shape-distance matrix of masks) and ``order`` (the cycle).

MASKS are PNG or GIF files, or folders of them (their .png/.gif files, in name order);
a pixel belongs to the animal where alpha > 127 for images with alpha, else where
gray > 127 (``imageio.load_mask``).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import numpy as np

from herdstudio.commands.args import POINTS, SEED, check_output_file
from herdstudio.core.errors import OrderingError, printable
from herdstudio.core.order.ordering import compute_cycle, flagged_reasons, left_out_reasons
from herdstudio.core.order.path.motion import CYCLES, METHODS, OrderResult, order_cycle
from herdstudio.core.order.quality import cycle_quality, stored_quality
from herdstudio.core.order.shape_context import COSTS, distance_matrix
from herdstudio.core.order.shape_context import METHODS as SHAPE_METHODS
from herdstudio.core.order.view_pose import view_poses
from herdstudio.core.pipeline import commit, ensure
from herdstudio.core.pose.facing_text import facing_lines, facing_report
from herdstudio.core.project.disk.atomic import atomic_save_npy, finite_json
from herdstudio.core.project.disk.folder_files import matrix_problem
from herdstudio.core.project.disk.imageio import load_mask
from herdstudio.core.project.disk.io import PROJECT_FILE, load_project
from herdstudio.core.project.disk.safefile import load_npy
from herdstudio.core.project.model import Distances, Parameters, Progress

MASK_SUFFIXES = (".png", ".gif")
DEFAULTS = Parameters()
"""Options left out take the project defaults (for a project folder: its own parameters)."""


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``distances`` and ``order`` to the CLI."""
    dist = subparsers.add_parser(
        "distances",
        help="shape-distance matrix of masks (shape contexts, Eq. 1)",
        description="Compute the symmetric shape-distance matrix of MASKS and save it as .npy "
        "(rows and columns in the order the masks are listed).",
    )
    _masks_argument(dist, required=True)
    dist.add_argument("--out", required=True, type=Path, metavar="D.npy", help="where to save")
    dist.add_argument(
        "--method", choices=SHAPE_METHODS, default="herdstudio", help="shape distance"
    )
    _shape_options(dist)
    dist.set_defaults(func=run_distances)

    order = subparsers.add_parser(
        "order",
        help="order masks (or a distance matrix) into a motion cycle",
        description="Order the snapshots into a motion cycle: outliers left out, the path "
        "through the two most distant snapshots that minimizes Eq. 5. Give MASKS, a "
        "project folder (each view is ordered with the project's parameters and "
        "constraints; nothing is saved), or --distances D.npy for a symmetric matrix "
        "(nodes named 0..N-1).",
    )
    _masks_argument(order, required=False)
    order.add_argument(
        "--distances", type=Path, metavar="D.npy", help="order this matrix instead of masks"
    )
    order.add_argument("--cycle", choices=CYCLES, help="cycle kind (auto)")
    order.add_argument("--method", choices=METHODS, help="optimizer (default)")
    order.add_argument("--seed", type=SEED, help="random seed (0)")
    order.add_argument("--shape-method", choices=SHAPE_METHODS, help="shape distance (herdstudio)")
    _shape_options(order)
    order.add_argument("--json", action="store_true", help="print one JSON object")
    order.set_defaults(func=run_order)


def _masks_argument(parser: argparse.ArgumentParser, *, required: bool) -> None:
    parser.add_argument(
        "masks",
        nargs="+" if required else "*",
        type=Path,
        metavar="MASKS",
        help="PNG/GIF mask files or folders of them (taken in name order)",
    )


def _shape_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--points", type=POINTS, help="contour points per mask (100)")
    parser.add_argument(
        "--cost", choices=COSTS, help=f"per-point cost (default {DEFAULTS.shape_cost})"
    )
    parser.add_argument(
        "--rotation-invariant",
        action="store_true",
        default=None,
        help="measure shape-context angles from the contour tangent",
    )


def expand_masks(items: Sequence[Path]) -> list[Path]:
    """Mask files from files and folders (a folder's .png/.gif files in name order)."""
    files: list[Path] = []
    for item in items:
        if item.is_dir():
            found = sorted(
                p for p in item.iterdir() if p.is_file() and p.suffix.lower() in MASK_SUFFIXES
            )
            if not found:
                raise OrderingError(f"{item}: the folder holds no .png or .gif mask")
            files.extend(found)
        elif item.exists():
            files.append(item)
        else:
            raise OrderingError(f"{item}: no such file or folder")
    return files


@contextmanager
def reported_warnings(command: str) -> Iterator[None]:
    """Print the warnings raised inside as one line each on stderr (no source path; each
    message once)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield
        finally:
            for message in dict.fromkeys(printable(str(w.message)) for w in caught):
                print(f"herdstudio {command}: warning: {message}", file=sys.stderr)


def _progress(label: str) -> Progress | None:
    """A one-line progress display on stderr when it is a terminal."""
    if not sys.stderr.isatty():
        return None

    def report(done: int, total: int) -> None:
        end = "\n" if done >= total else ""
        print(f"\r{label}: {done}/{total}", end=end, file=sys.stderr, flush=True)

    return report


def _matrix_of(
    files: list[Path], args: argparse.Namespace, method: str, command: str
) -> np.ndarray:
    masks = [load_mask(path) for path in files]
    with reported_warnings(command):
        return distance_matrix(
            masks,
            n_points=args.points or DEFAULTS.points,
            method=method,
            cost=args.cost or DEFAULTS.shape_cost,
            rotation_invariant=bool(args.rotation_invariant),
            names=[str(path) for path in files],
            progress=_progress("distances"),
        )


def run_distances(args: argparse.Namespace) -> int:
    """``herdstudio distances``: compute and save the matrix."""
    files = expand_masks(args.masks)
    if len(files) < 2:
        raise OrderingError(f"a distance matrix needs at least 2 masks, got {len(files)}")
    check_output_file(args.out, "--out", inputs=files)
    matrix = _matrix_of(files, args, args.method, "distances")
    check_output_file(args.out, "--out", inputs=files)
    atomic_save_npy(args.out, matrix)
    print(
        f"wrote {args.out}: {len(files)} x {len(files)} distances ({args.method}, "
        f"{args.points or DEFAULTS.points} points, {args.cost or DEFAULTS.shape_cost})"
    )
    for i, path in enumerate(files):
        print(f"  {i:4d}  {path}")
    return 0


def load_distances(path: Path) -> np.ndarray:
    """A matrix from a .npy file (no pickle), or an ``OrderingError`` saying what is wrong.

    The file must be a regular file whose header fits its size; the matrix square, of
    at least 3 snapshots, finite, non-negative and symmetric.
    """
    if path.suffix.lower() == ".npz":
        raise OrderingError(f"{path}: holds several arrays; save one matrix with numpy.save")
    matrix = load_npy(path, error=OrderingError)
    if matrix.ndim != 2 or matrix.shape[0] != matrix.shape[1]:
        raise OrderingError(f"{path}: a distance matrix must be square, got shape {matrix.shape}")
    if matrix.shape[0] < 3:
        raise OrderingError(f"{path}: at least 3 snapshots are needed, got {matrix.shape[0]}")
    if not np.issubdtype(matrix.dtype, np.number) or np.issubdtype(
        matrix.dtype, np.complexfloating
    ):
        raise OrderingError(f"{path}: holds {matrix.dtype}, not real numbers")
    matrix = matrix.astype(np.float64)
    if not np.isfinite(matrix).all():
        raise OrderingError(f"{path}: holds NaN or infinite distances")
    problem = matrix_problem(matrix)
    if problem:
        raise OrderingError(f"{path}: {problem}")
    return matrix


def run_order(args: argparse.Namespace) -> int:
    """``herdstudio order``: order masks or a matrix; print the cycle."""
    if args.distances is not None and args.masks:
        raise OrderingError("give either MASKS or --distances D.npy, not both")
    if len(args.masks) == 1 and (args.masks[0] / PROJECT_FILE).is_file():
        return _order_project(args)
    if args.distances is not None:
        matrix = load_distances(args.distances)
        names = [str(i) for i in range(len(matrix))] if matrix.ndim == 2 else []
    elif args.masks:
        files = expand_masks(args.masks)
        if len(files) < 3:
            raise OrderingError(f"at least 3 masks are needed to order a motion, got {len(files)}")
        matrix = _matrix_of(files, args, args.shape_method or DEFAULTS.shape_method, "order")
        names = [str(path) for path in files]
    else:
        raise OrderingError("give MASKS (files or folders) or --distances D.npy")
    result = order_cycle(
        matrix,
        cycle=args.cycle or DEFAULTS.cycle,
        method=args.method or DEFAULTS.optimizer,
        rng=DEFAULTS.seed if args.seed is None else args.seed,
        progress=_progress("search"),
    )
    ids = [str(i) for i in range(len(names))]
    quality = cycle_quality(
        [ids[i] for i in result.order], Distances(tuple(ids), matrix, ""), kind=result.kind
    )
    if args.json:
        print(finite_json({**as_json(result, names), "quality": quality and quality.as_json()}))
    else:
        print("\n".join(describe(result, names)))
        print(f"quality: {quality.text}" if quality else "quality: unknown")
    return 0


def _order_project(args: argparse.Namespace) -> int:
    """``herdstudio order PROJECT``: each view's cycle by snapshot id (the project is not saved)."""
    project = load_project(args.masks[0])
    given = {
        "cycle": args.cycle,
        "optimizer": args.method,
        "seed": args.seed,
        "shape_method": args.shape_method,
        "points": args.points,
        "shape_cost": args.cost,
        "rotation_invariant": args.rotation_invariant,
    }
    changes = {key: value for key, value in given.items() if value is not None}
    project.parameters = replace(project.parameters, **changes)
    out: dict[str, dict] = {}
    for view in project.views:
        with reported_warnings("order"):
            distances = ensure(
                project, ("distances",), views=[view], progress=_progress(f"view {view}")
            )
            commit(project, distances)
            cycle = compute_cycle(
                project,
                view,
                distances=project.distances[view],
                progress=_progress(f"view {view}"),
            )
        project.cycles[view] = cycle
        left_out = left_out_reasons(project, view)
        quality = stored_quality(cycle, project.distances.get(view))
        out[view] = {
            "order": list(cycle.order),
            "cycle": cycle.kind,
            "cost": cycle.cost,
            "outliers": list(cycle.outliers),
            "extremes": list(cycle.extremes),
            "left_out": left_out,
            "flagged": flagged_reasons(project, view),
            "view_pose": {s: [v.view, v.pose] for s, v in view_poses(project, view).items()},
            "quality": quality.as_json() if quality else None,
            "facing": facing_report(project, view),
        }
        if not args.json:
            constraints = project.constraints.get(view)
            pins = (
                f"; pinned: {', '.join(constraints.pinned)}"
                if constraints and constraints.pinned
                else ""
            )
            print(
                f"view {view}: {cycle.kind} cycle of {len(cycle.order)} snapshots, "
                f"cost {cycle.cost:.4f}{pins}"
            )
            print("  order: " + " ".join(cycle.order))
            print("  outliers: " + (" ".join(cycle.outliers) or "none"))
            for sid, why in left_out.items():
                print(f"  left out {sid}: {why}")
            for sid, why in out[view]["flagged"].items():
                print(f"  flagged {sid}: {why}")
            if quality is not None:
                print(f"  quality: {quality.text}")

            print("\n".join(f"  {line}" for line in facing_lines(project, view)))
    if args.json:
        print(finite_json(next(iter(out.values())) if len(out) == 1 else out))
    return 0


def as_json(result: OrderResult, names: Sequence[str]) -> dict:
    """The ``--json`` object: order, cycle, cost, outliers, extremes (by name)."""
    return {
        "order": [names[i] for i in result.order],
        "cycle": result.kind,
        "cost": result.cost,
        "outliers": [names[i] for i in result.outliers],
        "extremes": [names[i] for i in result.extremes],
    }


def describe(result: OrderResult, names: Sequence[str]) -> list[str]:
    """A readable summary of the cycle, one frame per line."""
    terms = ", ".join(f"{k} {v:.4f}" for k, v in result.terms.items())
    others = [f"{k} {v:.4f}" for k, v in result.alternatives.items() if k != result.kind]
    lines = [
        f"{result.kind} cycle of {len(result.order)} of {len(names)} snapshots: "
        f"cost {result.cost:.4f} ({terms})" + (f"; best {others[0]}" if others else ""),
        f"extremes: {names[result.extremes[0]]}, {names[result.extremes[1]]}",
        "outliers: " + (", ".join(names[i] for i in result.outliers) or "none"),
    ]
    lines += [f"  {n:3d}  {names[i]}" for n, i in enumerate(result.order, start=1)]
    left = sorted(set(range(len(names))) - set(result.order) - set(result.outliers))
    if left:
        lines.append("not in the cycle: " + ", ".join(names[i] for i in left))
    return lines

"""Rebuild this example project from Muybridge's plate 704 (a mastiff walking, two views).

    python examples/mastiff-two-views/make_example.py [--plate PATH] [--out DIR] [--check DIR]

The plate (public domain; see ATTRIBUTION.md) holds 4 rows of 6 numbered photographs:
rows 1 and 3 are view ``front`` (a front three-quarter view, frames 1-12), rows 2 and 4
view ``rear`` (a rear three-quarter view, the same 12 instants). Each view's two rows
are cropped from the plate (the cell boxes of ../shared/data/two-views/README.md) into
one photo of 6 x 2 cells, and everything after that is done by herdstudio's own
commands, printed as they run: ``herdstudio new`` with each view's axis as an angle
about the vertical, one ``herdstudio cut --project`` per frame (GrabCut in the cell,
with the strokes of ``STROKES``; every cut has a background disc over the printed frame
number), the order pinned to the plate's numbers, each view's heading set to the right
(the estimate is printed), ``herdstudio run`` (the fits, the link and the export) and
``herdstudio link`` (which prints it).
``--check`` writes overlays of the cuts and strokes.
"""

from __future__ import annotations

import argparse
import shlex
import shutil
import tempfile
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
from PIL import Image

from herdstudio.cli import main as herdstudio

HERE = Path(__file__).resolve().parent
PLATE = HERE.parents[2] / "shared/data/two-views/muybridge-704-mastiff-walk/muybridge-plate-704.jpg"
COLUMNS = ((69, 274), (280, 484), (490, 696), (702, 906), (912, 1119), (1125, 1331))
ROWS = ((53, 265), (290, 500), (523, 729), (751, 951))
"""The plate's cells (x0-x1, y0-y1 inclusive), from the data set's README."""
MARGIN = 3
"""Pixels of gutter kept around the cells when a view's rows are cropped."""
INSET = 2
"""Pixels of each cell left out of its GrabCut rectangle (the cell's dark frame)."""
VIEWS = {"front": ((0, 2), 45.0), "rear": ((1, 3), -60.0)}
"""Each view's plate rows and its axis in degrees about the vertical (0 side, 90 front,
-90 rear): see the README for how they were estimated."""
NUMBER = ("bg", 11, -11, 11)
"""A background disc over the printed frame number (x from the left, y from the bottom)."""
STROKES: dict[str, list[list[tuple[str, int, int, int]]]] = {
    # per view, per frame: (kind, x, y, radius) in the cell's own pixels
    "front": [
        [
            ("fg", 150, 85, 7),
            ("fg", 140, 72, 5),
            ("fg", 165, 140, 3),
            ("fg", 172, 165, 3),
            ("bg", 120, 130, 10),
            ("bg", 62, 122, 5),
        ],
        [
            ("fg", 165, 85, 7),
            ("fg", 170, 100, 5),
            ("fg", 158, 140, 3),
            ("fg", 165, 165, 3),
            ("bg", 150, 45, 4),
            ("bg", 125, 135, 10),
            ("bg", 110, 115, 6),
        ],
        [
            ("fg", 150, 95, 8),
            ("fg", 155, 105, 4),
            ("fg", 145, 140, 3),
            ("fg", 148, 165, 3),
            ("bg", 120, 130, 9),
            ("bg", 110, 170, 6),
            ("bg", 115, 158, 4),
        ],
        [
            ("fg", 160, 90, 8),
            ("fg", 165, 110, 5),
            ("fg", 150, 75, 4),
            ("fg", 115, 130, 3),
            ("bg", 75, 150, 4),
            ("bg", 185, 100, 6),
            ("bg", 75, 168, 5),
        ],
        [("fg", 150, 80, 8), ("fg", 155, 95, 6), ("fg", 160, 110, 4), ("bg", 90, 135, 8)],
        [
            ("fg", 155, 70, 8),
            ("fg", 165, 85, 6),
            ("fg", 175, 100, 4),
            ("fg", 63, 115, 3),
            ("bg", 110, 130, 8),
        ],
        [
            ("fg", 145, 75, 8),
            ("fg", 150, 60, 6),
            ("fg", 155, 85, 5),
            ("fg", 50, 130, 3),
            ("fg", 45, 150, 3),
            ("fg", 130, 140, 3),
            ("fg", 138, 165, 3),
            ("fg", 135, 125, 3),
            ("bg", 95, 125, 8),
        ],
        [
            ("fg", 150, 90, 8),
            ("fg", 140, 100, 6),
            ("fg", 150, 120, 4),
            ("fg", 45, 125, 3),
            ("fg", 38, 150, 3),
            ("fg", 105, 135, 3),
            ("fg", 110, 155, 3),
            ("bg", 75, 120, 6),
        ],
        [
            ("fg", 145, 80, 8),
            ("fg", 150, 70, 6),
            ("fg", 155, 95, 5),
            ("fg", 50, 110, 3),
            ("fg", 40, 140, 3),
            ("fg", 108, 140, 3),
            ("fg", 112, 165, 3),
            ("fg", 165, 150, 3),
            ("bg", 150, 135, 7),
            ("bg", 135, 160, 7),
            ("bg", 150, 172, 5),
        ],
        [
            ("fg", 145, 80, 8),
            ("fg", 150, 100, 5),
            ("fg", 160, 150, 3),
            ("fg", 172, 170, 3),
            ("bg", 115, 135, 8),
            ("bg", 125, 162, 8),
            ("bg", 110, 120, 5),
        ],
        [
            ("fg", 145, 85, 8),
            ("fg", 135, 95, 6),
            ("fg", 140, 110, 4),
            ("fg", 60, 120, 3),
            ("fg", 65, 150, 3),
            ("fg", 85, 160, 3),
            ("fg", 150, 130, 3),
            ("fg", 155, 160, 3),
            ("bg", 115, 130, 6),
        ],
        [
            ("fg", 160, 85, 8),
            ("fg", 145, 75, 5),
            ("fg", 160, 95, 6),
            ("fg", 170, 115, 4),
            ("fg", 158, 140, 3),
            ("fg", 160, 165, 3),
            ("fg", 105, 125, 3),
            ("fg", 68, 150, 3),
            ("bg", 130, 172, 6),
            ("bg", 185, 165, 6),
        ],
    ],
    "rear": [
        [("fg", 80, 50, 5), ("fg", 72, 130, 3), ("fg", 75, 165, 3)],
        [("fg", 62, 80, 3), ("fg", 62, 120, 3), ("fg", 65, 160, 3)],
        [],
        [],
        [("fg", 60, 130, 3), ("fg", 50, 155, 3)],
        [("fg", 62, 100, 3), ("fg", 58, 140, 3)],
        [],
        [],
        [("fg", 85, 120, 3), ("fg", 80, 150, 3)],
        [("bg", 108, 145, 5), ("bg", 140, 140, 4)],
        [],
        [("fg", 52, 130, 3), ("fg", 50, 150, 3), ("fg", 85, 140, 3), ("fg", 88, 160, 3)],
    ],
}


def crop_view(plate: np.ndarray, rows: tuple[int, int]) -> tuple[np.ndarray, list[tuple]]:
    """A view's two plate rows stacked into one photo, and its 12 cells (x, y, w, h) there."""
    x0, x1 = COLUMNS[0][0] - MARGIN, COLUMNS[-1][1] + MARGIN + 1
    bands, cells, top = [], [], 0
    for r in rows:
        y0, y1 = ROWS[r][0] - MARGIN, ROWS[r][1] + MARGIN + 1
        bands.append(plate[y0:y1, x0:x1])
        for a, b in COLUMNS:
            cells.append((a - x0, top + MARGIN, b - a + 1, ROWS[r][1] - ROWS[r][0] + 1))
        top += y1 - y0
    return np.vstack(bands), cells


def cut_args(project: Path, view: str, number: int, cell: tuple, strokes: list) -> list[str]:
    """``herdstudio cut`` of one frame: its cell's rectangle, its strokes, the number masked."""
    x, y, w, h = cell
    rect = (x + INSET, y + INSET, w - 2 * INSET, h - 2 * INSET)
    args = ["cut", "--project", str(project), "--view", view, "--name", f"{view}{number:02d}"]
    args += ["--rect", ",".join(map(str, rect))]
    number_kind, nx, ny, nr = NUMBER
    for kind, sx, sy, radius in [(number_kind, nx, h + ny, nr), *strokes]:
        args += [f"--{kind}", f"{x + sx},{y + sy},{radius}"]
    return args


def run(args: list[str]) -> None:
    """One herdstudio command, printed as a user would type it."""
    print("$ herdstudio " + shlex.join(args), flush=True)
    code = herdstudio(args)
    if code:
        raise SystemExit(f"herdstudio {args[0]} failed ({code})")


def pin_plate_order(folder: Path) -> None:
    """Pin each view's cycle to the plate's numbers (as a user reads them) and order it.

    The 12 frames are one continuous stride, so the cycle is full (``cycle = "full"``, the
    Graph panel's choice): left to itself, the size-normalised shape distances take the
    front view for a half cycle played back and forth.
    """
    from herdstudio.core.order.ordering import compute_cycle, compute_distances
    from herdstudio.core.project.disk.io import load_project, save_project
    from herdstudio.core.project.model import OrderingConstraints

    project = load_project(folder)
    project.parameters = replace(project.parameters, cycle="full")
    for view in project.views:
        snaps = sorted(project.snapshots_of(view), key=lambda s: s.name)
        project.constraints[view] = OrderingConstraints(pinned=tuple(s.id for s in snaps))
        project.distances[view] = compute_distances(project, view)
        project.cycles[view] = replace(compute_cycle(project, view))
    save_project(project)


def face_right(folder: Path) -> None:
    """Each view's heading, corrected by hand to what the plate shows: the dog faces right.

    The estimate (``heading.compute_heading``) is made and printed first; on the front
    view it takes six frames to face the other way (a three-quarter view with the head
    lowered). The user's correction is what the H key does in the GUI, for every frame.
    """
    from herdstudio.core.pose.heading import apply_heading, compute_heading
    from herdstudio.core.project.disk.io import load_project, save_project

    project = load_project(folder)
    for view in project.views:
        estimate = compute_heading(project, view)
        other = [sid for sid, f in estimate.snapshots.items() if f != "right"]
        print(f"heading {view}: estimated {estimate.facing}; facing left: {other or 'none'}")
        right = dict.fromkeys(estimate.snapshots, "right")
        corrected = replace(estimate, facing="right", snapshots=right)
        apply_heading(project, corrected)
    save_project(project)


def check_overlay(folder: Path, view: str, out: Path) -> None:
    """The view's photo with every cut tinted and every stroke drawn, at twice the size."""
    from herdstudio.core.project.disk.io import load_project

    project = load_project(folder)
    image = cv2.imread(str(project.image_path(view)))
    for snap in project.snapshots_of(view):
        x, y, w, h = snap.bbox
        region = image[y : y + h, x : x + w]
        region[snap.mask] = (0.55 * region[snap.mask] + [0, 0, 110]).astype(np.uint8)
    _, cells = crop_view(cv2.imread(str(PLATE)), VIEWS[view][0])
    for cell, strokes in zip(cells, STROKES[view], strict=True):
        for kind, sx, sy, radius in strokes:
            color = (0, 255, 0) if kind == "fg" else (255, 128, 0)
            cv2.circle(image, (cell[0] + sx, cell[1] + sy), radius, color, 1)
    cv2.imwrite(str(out), cv2.resize(image, None, fx=2, fy=2, interpolation=cv2.INTER_CUBIC))


def frames_figure(folder: Path, out: Path) -> None:
    """Both views' photos with every cut outlined, at half size: the README's figure."""
    from herdstudio.core.project.disk.io import load_project

    project = load_project(folder)
    rows = []
    for view in project.views:
        image = cv2.imread(str(project.image_path(view)))
        for snap in project.snapshots_of(view):
            x, y, w, h = snap.bbox
            outline, _ = cv2.findContours(
                snap.mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE
            )
            cv2.drawContours(image[y : y + h, x : x + w], outline, -1, (40, 40, 230), 2)
        rows.append(image)
    width = min(r.shape[1] for r in rows)
    figure = np.vstack([r[:, :width] for r in rows])
    half = (figure.shape[1] // 2, figure.shape[0] // 2)
    small = cv2.cvtColor(cv2.resize(figure, half, interpolation=cv2.INTER_AREA), cv2.COLOR_BGR2RGB)
    Image.fromarray(small).quantize(colors=96).save(out, optimize=True)  # a small PNG


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plate", type=Path, default=PLATE, help="the plate JPEG")
    parser.add_argument("--out", type=Path, default=HERE, help="the project folder to write")
    parser.add_argument("--check", type=Path, help="write cut overlays into this folder")
    parser.add_argument("--cuts-only", action="store_true", help="stop after the cuts")
    parser.add_argument("--no-export", action="store_true", help="stop after the link")
    args = parser.parse_args()
    plate = cv2.imread(str(args.plate))
    if plate is None:
        raise SystemExit(f"cannot read the plate {args.plate}")
    work = Path(tempfile.mkdtemp(prefix="mastiff-"))
    photos = []
    for view, (rows, _) in VIEWS.items():
        photos.append(work / f"plate704-{view}.jpg")
        cv2.imwrite(str(photos[-1]), crop_view(plate, rows)[0], [cv2.IMWRITE_JPEG_QUALITY, 90])
    project = work / "mastiff.herd"
    new = ["new", *map(str, photos), "--out", str(project), "--template", "dog"]
    for _, degrees in VIEWS.values():
        new.append(f"--axis={degrees:g}")
    run(new)
    _rename_views(project)
    for view, (rows, _) in VIEWS.items():
        _, cells = crop_view(plate, rows)
        for number, (cell, strokes) in enumerate(zip(cells, STROKES[view], strict=True), 1):
            run(cut_args(project, view, number, cell, strokes))
        if args.check:
            args.check.mkdir(parents=True, exist_ok=True)
            check_overlay(project, view, args.check / f"cut-{view}.png")
    frames_figure(project, work / "frames.png")
    if args.cuts_only:
        return
    pin_plate_order(project)
    face_right(project)
    everything = ["run", str(project)]  # headings, fits and the link, then the export
    if not args.no_export:
        formats = ["player", "sheet", "bvh", "poses", "gif"]
        small = ["--scale", "0.6", "--resample", "smooth"]  # keeps the example small
        everything += ["--export", str(work / "export"), "--formats", *formats, *small]
    run(everything)
    run(["link", str(project)])  # up to date by now: prints the link and its confidence
    _install(work, project, args.out)


def _rename_views(folder: Path) -> None:
    """Name the views after their cameras (``new`` names custom axes view01, view02)."""
    from herdstudio.core.project.disk.io import load_project, save_project

    project = load_project(folder)
    names = dict(zip(project.views, VIEWS, strict=True))
    project.views = {names[k]: replace(v, id=names[k]) for k, v in project.views.items()}
    save_project(project)


def _install(work: Path, project: Path, out: Path) -> None:
    """Copy the built project and its export into ``out`` (this folder by default)."""
    out.mkdir(parents=True, exist_ok=True)
    for name in ("project.json", "images", "masks", "results", "export", "frames.png"):
        target = out / name
        if target.is_dir():
            shutil.rmtree(target)
        source = (work if name in ("export", "frames.png") else project) / name
        if source.is_dir():
            shutil.copytree(source, target)
        elif source.exists():
            shutil.copy2(source, target)
    print(f"saved {out}")


if __name__ == "__main__":
    main()

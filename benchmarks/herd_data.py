"""The labelled COCO herd photos of ``../shared/data/coco-herds``, as the benchmarks read
them, and the baseline tree they compare against.

``photo_project(photo_id)`` is one side view with a snapshot per labelled animal (``a01``…
left to right) and each snapshot's hand-label row; masks come from the COCO instances JSON
for the train photos and from the panoptic PNGs for the val ones (5992, 7108). herdstudio
is imported only when a project is built, so the caller decides which tree is on the path.
"""

from __future__ import annotations

import contextlib
import csv
import io
import subprocess
import tarfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
DATA = REPO.parent / "shared" / "data" / "coco-herds"
TUNED = (143, 312, 520, 597, 154)
HELD_OUT = (5992, 7108, 144)
VAL = (5992, 7108, 11760)
TEMPLATES = {
    "elephant": "elephant",
    "bird": "goose",
    "zebra": "horse",
    "giraffe": "horse",
    "sheep": "quadruped",
}


def labels(photo_id: int) -> list[dict]:
    """The hand-label rows of one photo, in file order."""
    with open(DATA / "labels-facing-view-pose.csv", newline="") as f:
        return [r for r in csv.DictReader(f) if int(r["image_id"]) == photo_id]


def photo_masks(photo_id: int) -> tuple[Path, list[tuple[dict, np.ndarray]]]:
    """The photo's path and each labelled animal's photo-sized bool mask."""
    rows = labels(photo_id)
    if photo_id in VAL:
        from PIL import Image

        name = DATA / f"panoptic/panoptic_val2017/{photo_id:012d}.png"
        png = np.asarray(Image.open(name)).astype(np.int64)
        seg = png[..., 0] + 256 * png[..., 1] + 65536 * png[..., 2]
        photo = DATA / f"images/val2017/{photo_id:012d}.jpg"
        return photo, [(r, seg == int(r["annotation_id"])) for r in rows]
    from pycocotools.coco import COCO

    with contextlib.redirect_stdout(io.StringIO()):
        coco = COCO(str(DATA / "coco-instances" / "instances_train2017.json"))
    photo = DATA / f"images/train2017/{photo_id:012d}.jpg"
    masks = [coco.annToMask(coco.loadAnns(int(r["annotation_id"]))[0]) > 0 for r in rows]
    return photo, list(zip(rows, masks, strict=True))


def photo_project(photo_id: int):
    """(project, {snapshot id: label row}): one side view, a snapshot per labelled animal."""
    from herdstudio.core.project.model import Project, Snapshot, View

    photo, animals = photo_masks(photo_id)
    template = TEMPLATES.get(animals[0][0]["category"], "quadruped")
    project = Project()
    project.views["side"] = View("side", str(photo), "side", template)
    by_id = {}
    for k, (row, mask) in enumerate(sorted(animals, key=lambda a: np.nonzero(a[1])[1].min())):
        ys, xs = np.nonzero(mask)
        x0, y0, x1, y1 = int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1
        sid = f"a{k + 1:02d}"
        project.snapshots[sid] = Snapshot(
            sid, "side", mask[y0:y1, x0:x1], (x0, y0, x1 - x0, y1 - y0)
        )
        by_id[sid] = row
    return project, by_id


def extract_tree(commit: str, folder: Path) -> Path:
    """``herdstudio/`` and ``resources/`` of ``commit`` under ``folder`` (kept if there)."""
    if (folder / "herdstudio").is_dir():
        return folder
    archive = subprocess.run(
        ["git", "-C", str(REPO), "archive", "--format=tar", commit, "herdstudio", "resources"],
        capture_output=True,
        check=True,
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")
    return folder

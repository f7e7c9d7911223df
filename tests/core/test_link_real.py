"""Two real views of one species: COCO 154 (zebras side-on) and COCO 11760 (front-on).

COCO images may not be shipped, so this reads ``../shared/data/coco-herds``. The zebras
are cut with the tool's GrabCut from the COCO boxes (no strokes, as a first pass would
be), then ordered, fitted and linked by the pipeline. Three grazing or standing zebras
per view are not a gait cycle: the honest answer is an ambiguous link, and that is what
the link must say rather than pick a shift silently.
"""

from __future__ import annotations

import json
import warnings

import pytest

with warnings.catch_warnings():  # bvhio 1.5 imports PyGLM as "glm", which PyGLM deprecates
    warnings.simplefilter("ignore", PendingDeprecationWarning)
    import bvhio

from herdstudio.core.cut.segmentation import grabcut
from herdstudio.core.export.bvh import project_bvh
from herdstudio.core.pipeline import is_current, run_pipeline
from herdstudio.core.pose.template_json import load_template
from herdstudio.core.project.disk.imageio import load_image
from herdstudio.core.project.model import Project, Snapshot, View

ZEBRA = 24  # COCO category id


def _boxes(folder, image_id: int, shape) -> list[list[float]]:
    """Zebra boxes (x, y, w, h): the instances JSON for train images, YOLO boxes for val."""
    if image_id == 154:
        data = json.loads((folder / "coco-instances" / "instances_train2017.json").read_text())
        return [
            a["bbox"]
            for a in data["annotations"]
            if a["image_id"] == image_id and a["category_id"] == ZEBRA
        ]
    height, width = shape[:2]
    boxes = []
    for line in (folder / "yolo-det" / "val2017" / f"{image_id:012d}.txt").read_text().split("\n"):
        if line.strip():
            _, cx, cy, w, h = map(float, line.split())
            boxes.append([(cx - w / 2) * width, (cy - h / 2) * height, w * width, h * height])
    return boxes


@pytest.mark.slow
def test_zebras_side_and_front_link_through_what_both_see(shared_data, tmp_path):
    folder = shared_data / "coco-herds"
    photos = {
        "side": folder / "images" / "train2017" / "000000000154.jpg",
        "front": folder / "images" / "val2017" / "000000011760.jpg",
    }
    project = Project()
    for view, photo in photos.items():
        project.views[view] = View(view, str(photo), axis=view, template="horse")
        image = load_image(photo)[..., :3]
        for k, box in enumerate(_boxes(folder, 154 if view == "side" else 11760, image.shape)):
            cut = grabcut(image, box)
            project.snapshots[f"{view}{k}"] = Snapshot(f"{view}{k}", view, cut.mask, cut.bbox)
    run_pipeline(project, save=False)
    assert set(project.cycles) == {"side", "front"}
    assert min(fit.iou for fit in project.fits.values()) > 0.6
    link = project.link
    assert link is not None and link.views == ("side", "front") and link.method == "shared"
    assert len(link.costs_forward) == len(link.costs_reversed) == len(link.pairs)
    assert link.ambiguous and link.confidence < 0.1  # three standing zebras: no gait to sync
    text, notes = project_bvh(project, link_current=is_current(project, "link"))
    assert "composed 3-D motion of side + front" in notes[-1]
    path = tmp_path / "zebras.bvh"
    path.write_text(text)
    bvh = bvhio.readAsBvh(str(path))
    assert bvh.FrameCount == len(link.pairs)
    assert len(bvh.Root.layout()) == len(load_template("horse").names)

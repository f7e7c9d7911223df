"""View and pose: front-view, lying and calf silhouettes in a side-view herd are left out
(or flagged) with their reason, a pinned one stays in, and the rule can be turned off."""

from __future__ import annotations

import dataclasses
import json
import warnings

import cv2
import numpy as np
import pytest
from factories.export_synth import draw_animal
from view_pose_synth import front_view, herd_project, lying

from herdstudio.core.order import ordering
from herdstudio.core.order.view_pose import (
    breaking_calves,
    calf_reasons,
    herd_reasons,
    herd_view_poses,
    silhouette_traits,
)
from herdstudio.core.project.model import OrderingConstraints, Project, Snapshot, View


def test_front_and_lying_silhouettes_are_left_out_with_their_reason():
    project = herd_project({"front": front_view(28), "lying": lying(22)})
    project.cycles["v"] = ordering.compute_cycle(project, "v")
    reasons = ordering.left_out_reasons(project, "v")
    assert reasons["front"].startswith("seen from the front or from behind")
    assert reasons["lying"].startswith("lying down")
    assert not {"front", "lying"} & set(project.cycles["v"].order)
    assert all(f"s{i}" not in reasons or "optimizer" in reasons[f"s{i}"] for i in range(6))


def test_a_pinned_front_view_stays_in_and_the_option_turns_the_rule_off():
    project = herd_project({"front": front_view(28), "lying": lying(22)})
    project.constraints["v"] = OrderingConstraints(pinned=("front",))
    cycle = ordering.compute_cycle(project, "v")
    assert "front" in cycle.order and "lying" not in cycle.order
    assert "kept: pinned" in ordering.flagged_reasons(project, "v")["front"]
    project.constraints.clear()
    project.parameters = dataclasses.replace(project.parameters, leave_out_view_pose=False)
    assert ordering.ordered_left_out(project, "v") == {}


def test_changing_the_rule_makes_the_stored_cycle_stale():
    from herdstudio.core import pipeline

    project = herd_project({"front": front_view(28)})
    pipeline.run_pipeline(project, ("distances", "cycle"), sprites=False, save=False)
    assert pipeline.status(project, ["cycle"], keys=["v"])[0].state == "up to date"
    project.parameters = dataclasses.replace(project.parameters, leave_out_view_pose=False)
    assert pipeline.status(project, ["cycle"], keys=["v"])[0].state == "stale"


def test_each_snapshot_gets_a_view_and_a_pose():
    masks = [draw_animal(i / 6, 22)[0] for i in range(6)] + [front_view(28), lying(22)]
    found = [(v.view, v.pose) for v in herd_view_poses(masks)]
    assert found == [("side", "")] * 6 + [("front or rear", ""), ("side", "lying")]


def test_side_view_walkers_and_a_small_whole_one_are_not_left_out():
    masks = [draw_animal(i / 7, size)[0] for i, size in enumerate((20, 22, 24, 21, 23, 22, 12))]
    assert herd_reasons(masks) == [""] * 7
    assert calf_reasons(masks) == [""] * 7  # small, same proportions: a far animal


def test_a_calf_with_other_proportions_is_flagged_and_left_out_only_where_it_breaks():
    calf = draw_animal(0.3, 10)[0]
    calf = cv2.resize(calf.astype(np.uint8), (calf.shape[1], int(calf.shape[0] * 1.5))) > 0
    masks = [draw_animal(i / 6, 22)[0] for i in range(6)] + [calf]
    flags = calf_reasons(masks)
    assert flags[-1].startswith("much smaller than the herd: a calf?")
    assert flags[:-1] == [""] * 6
    ids = [f"s{i}" for i in range(7)]
    near = np.ones((7, 7)) - np.eye(7)
    assert breaking_calves(near, ids, ["s6"]) == {}
    far = near.copy()
    far[6, :6] = far[:6, 6] = 2.0
    assert set(breaking_calves(far, ids, ["s6"])) == {"s6"}


def test_traits_do_not_depend_on_resolution():
    small, big = draw_animal(0.2, 20)[0], draw_animal(0.2, 60)[0]
    a, b = silhouette_traits(small), silhouette_traits(big)
    assert abs(a.aspect - b.aspect) < 0.1 and abs(a.symmetry - b.symmetry) < 0.1
    assert silhouette_traits(front_view(28)).symmetry > 0.85


@pytest.mark.slow
def test_order_json_and_info_carry_the_reasons_and_the_quality(tmp_path, capsys):
    from PIL import Image

    from herdstudio.cli import main
    from herdstudio.core.project.disk.io import save_project

    project = herd_project({"front": front_view(28)})
    project.views["v"] = View("v", str(tmp_path / "photo.png"))
    Image.fromarray(np.full((100, 1400, 3), 200, np.uint8)).save(tmp_path / "photo.png")
    folder = save_project(project, tmp_path / "p.herd")
    assert main(["order", str(folder), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["left_out"]["front"].startswith("seen from the front")
    assert result["quality"]["verdict"] in ("smooth", "uneven", "jerky", "no clear motion")
    assert result["quality"]["frames"] == len(result["order"])
    assert result["view_pose"]["front"] == ["front or rear", ""]
    assert result["view_pose"]["s0"] == ["side", ""]
    assert main(["run", str(folder)]) == 0
    capsys.readouterr()
    assert main(["info", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "left out front: seen from the front" in out
    assert "    quality: " in out


def test_a_project_saved_before_the_rule_loads_with_it_on(tmp_path):
    from PIL import Image

    from herdstudio.core.project.disk.io import load_project, save_project

    project = herd_project({})
    project.views["v"] = View("v", str(tmp_path / "photo.png"))
    Image.fromarray(np.full((100, 1400, 3), 200, np.uint8)).save(tmp_path / "photo.png")
    folder = save_project(project, tmp_path / "p.herd")
    document = json.loads((folder / "project.json").read_text())
    document["parameters"].pop("leave_out_view_pose")
    (folder / "project.json").write_text(json.dumps(document))
    assert load_project(folder).parameters.leave_out_view_pose is True


def coco_project(data, image_id: int) -> Project:
    """One side view, a snapshot per COCO instance of the photo (real masks)."""
    import contextlib
    import io

    from pycocotools.coco import COCO

    with contextlib.redirect_stdout(io.StringIO()):
        coco = COCO(str(data / "coco-herds" / "coco-instances" / "instances_train2017.json"))
    photo = data / "coco-herds" / "images" / "train2017" / f"{image_id:012d}.jpg"
    project = Project()
    project.views["side"] = View("side", str(photo), "side")
    for k, ann in enumerate(coco.loadAnns(coco.getAnnIds(imgIds=image_id, iscrowd=False))):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)  # pycocotools on NumPy 2
            mask = coco.annToMask(ann) > 0
        ys, xs = np.nonzero(mask)
        box = (
            int(xs.min()),
            int(ys.min()),
            int(xs.max() - xs.min() + 1),
            int(ys.max() - ys.min() + 1),
        )
        crop = mask[box[1] : box[1] + box[3], box[0] : box[0] + box[2]]
        project.snapshots[f"a{k}"] = Snapshot(f"a{k}", "side", crop, box, name=str(ann["id"]))
    return project


@pytest.mark.slow
def test_real_herds_side_view_elephants_stay_and_birds_seen_from_behind_go(shared_data):
    walkers = coco_project(shared_data, 597)  # seven elephants walking side-on, two calves
    assert ordering.ordered_left_out(walkers, "side") == {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a few pixels of a mask in separate pieces
        assert len(ordering.compute_cycle(walkers, "side").order) == 7
    perched = coco_project(shared_data, 143)  # six of eight birds seen from behind
    rear = {"271928", "42884", "42434", "41866", "40595", "1815195"}
    left = ordering.ordered_left_out(perched, "side")
    assert all(why.startswith("seen from the front or from behind") for why in left.values())
    assert {perched.snapshots[s].name for s in left} <= rear and len(left) >= 4


def test_a_piece_cut_by_the_edge_with_no_legs_is_left_out_unless_pinned():
    """A head or rump whose legs the frame cut off (COCO 312's head-only elephant)."""
    head = cv2.ellipse(np.zeros((44, 38), np.uint8), (19, 22), (19, 22), 0, 0, 360, 1, -1) > 0
    head[12:32, 0] = True  # reaches the photo's left edge; as big as the others, no legs
    project = herd_project({"head": head})
    box = project.snapshots["head"].bbox
    project.snapshots["head"] = dataclasses.replace(
        project.snapshots["head"], bbox=(0, box[1], box[2], box[3])
    )
    project.cycles["v"] = ordering.compute_cycle(project, "v")
    reason = ordering.left_out_reasons(project, "v")["head"]
    assert reason.startswith("only a piece: cut by the photo's edge, shorter than the herd's")
    project.constraints["v"] = OrderingConstraints(pinned=("head",))
    assert "head" in ordering.compute_cycle(project, "v").order

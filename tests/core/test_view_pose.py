"""View and pose: front-view, lying and calf silhouettes in a side-view herd are left out
(or flagged) with their reason, a pinned one stays in, and the rule can be turned off."""

from __future__ import annotations

import dataclasses
import json

import cv2
import numpy as np
from export_synth import draw_animal

from herdstudio.core.order import ordering
from herdstudio.core.order.view_pose import (
    breaking_calves,
    calf_reasons,
    herd_reasons,
    silhouette_traits,
)
from herdstudio.core.project.model import OrderingConstraints, Parameters, Project, Snapshot, View


def front_view(size: float) -> np.ndarray:
    """An animal facing the camera: a narrow body, the head on top, two parallel legs."""
    w, h = int(1.4 * size), int(2.6 * size)
    canvas = np.zeros((h, w), np.uint8)
    cx = w // 2
    cv2.ellipse(
        canvas, (cx, round(1.1 * size)), (round(0.5 * size), round(0.55 * size)), 0, 0, 360, 1, -1
    )
    cv2.circle(canvas, (cx, round(0.45 * size)), round(0.35 * size), 1, -1)
    for dx in (-0.25, 0.25):
        x = round(cx + dx * size)
        cv2.line(canvas, (x, round(1.4 * size)), (x, h - 2), 1, max(2, round(0.15 * size)))
    return canvas.astype(bool)


def lying(size: float) -> np.ndarray:
    """An animal lying down: a flat body on the ground, the head up at one end, no legs."""
    w, h = int(3.0 * size), int(1.1 * size)
    canvas = np.zeros((h, w), np.uint8)
    cv2.ellipse(
        canvas,
        (round(1.4 * size), round(0.75 * size)),
        (round(1.3 * size), round(0.33 * size)),
        0,
        0,
        360,
        1,
        -1,
    )
    cv2.circle(canvas, (round(2.6 * size), round(0.4 * size)), round(0.3 * size), 1, -1)
    return canvas.astype(bool)


def herd_project(extra: dict[str, np.ndarray]) -> Project:
    """Six side-view walkers at several gait phases, plus the ``extra`` masks."""
    project = Project(parameters=Parameters(auto_heading=False))
    project.views["v"] = View("v", "/nonexistent.png")
    masks = {
        f"s{i}": draw_animal(i / 6, size)[0] for i, size in enumerate((20, 22, 24, 21, 23, 22))
    }
    x = 10
    for sid, mask in {**masks, **extra}.items():
        project.snapshots[sid] = Snapshot(sid, "v", mask, (x, 10, mask.shape[1], mask.shape[0]))
        x += mask.shape[1] + 10
    return project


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
    pipeline.ensure(project, ("distances", "cycle"))
    assert pipeline.status(project, ["cycle"], keys=["v"])[0].state == "up to date"
    project.parameters = dataclasses.replace(project.parameters, leave_out_view_pose=False)
    assert pipeline.status(project, ["cycle"], keys=["v"])[0].state == "stale"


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


def test_order_json_and_info_carry_the_reasons_and_the_quality(tmp_path, capsys):
    from PIL import Image

    from herdstudio.cli import main
    from herdstudio.core.project.io import save_project

    project = herd_project({"front": front_view(28)})
    project.views["v"] = View("v", str(tmp_path / "photo.png"))
    Image.fromarray(np.full((100, 1400, 3), 200, np.uint8)).save(tmp_path / "photo.png")
    folder = save_project(project, tmp_path / "p.herd")
    assert main(["order", str(folder), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["left_out"]["front"].startswith("seen from the front")
    assert result["quality"]["verdict"] in ("smooth", "uneven", "jerky")
    assert result["quality"]["frames"] == len(result["order"])
    assert main(["run", str(folder)]) == 0
    capsys.readouterr()
    assert main(["info", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "left out front: seen from the front" in out
    assert "    quality: " in out


def test_a_project_saved_before_the_rule_loads_with_it_on(tmp_path):
    from PIL import Image

    from herdstudio.core.project.io import load_project, save_project

    project = herd_project({})
    project.views["v"] = View("v", str(tmp_path / "photo.png"))
    Image.fromarray(np.full((100, 1400, 3), 200, np.uint8)).save(tmp_path / "photo.png")
    folder = save_project(project, tmp_path / "p.herd")
    document = json.loads((folder / "project.json").read_text())
    document["parameters"].pop("leave_out_view_pose")
    (folder / "project.json").write_text(json.dumps(document))
    assert load_project(folder).parameters.leave_out_view_pose is True

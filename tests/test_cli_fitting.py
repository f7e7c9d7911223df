"""``herdstudio fit`` and ``herdstudio link`` from the command line."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from herdstudio.cli import main
from herdstudio.core.pose.kinematics import Placement
from herdstudio.core.pose.planar import PlanarChain
from herdstudio.core.pose.render import render_skeleton
from herdstudio.core.pose.template_json import load_template
from herdstudio.core.project.disk.atomic import atomic_save_png
from herdstudio.core.project.disk.imageio import save_mask
from herdstudio.core.project.model import Cycle, Snapshot


def _horse_mask(axis="side", phase=0.0, shape=(240, 320)):
    template = load_template("horse")
    chain = PlanarChain(template, axis)
    theta = np.zeros(len(template.names))
    for name, amplitude in (("hip_r", 25), ("hip_l", -25), ("shoulder_r", -20), ("neck", 10)):
        theta[template.index(name)] = math.radians(amplitude * math.cos(phase))
    extent = np.abs(chain.positions(theta)).max()
    placement = Placement(shape[1] / 2, shape[0] / 2, 0.4 * min(shape) / extent)
    return render_skeleton(template, chain.pose(theta), axis, placement, shape)


def test_fit_prints_json_and_saves_an_overlay(tmp_path, capsys):
    path = tmp_path / "horse.png"
    save_mask(path, _horse_mask())
    overlay = tmp_path / "overlay.png"
    code = main(
        [
            "fit",
            str(path),
            "--template",
            "horse",
            "--view",
            "side",
            "--json",
            "--budget",
            "3000",
            "--overlay",
            str(overlay),
        ]
    )
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert report["iou"] > 0.9
    assert set(report["placement"]) == {"tx", "ty", "scale", "flip"}
    assert len(report["pose"]) == len(load_template("horse").names)
    assert all(len(q) == 4 for q in report["pose"].values())
    assert overlay.stat().st_size > 0


def test_fit_prints_a_summary_and_takes_a_custom_axis(tmp_path, capsys):
    path = tmp_path / "horse.png"
    save_mask(path, _horse_mask(axis=(0.2, 0.3, 1.0)))
    assert (
        main(["fit", str(path), "--template", "horse", "--view", "0.2,0.3,1", "--budget", "800"])
        == 0
    )
    out = capsys.readouterr().out
    assert "IoU" in out and "placement" in out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--template", "horse", "--view", "0,0,0"], "length 0"),
        (["--template", "zebra"], "unknown template 'zebra'"),
        (["--template", "horse", "--view", "sideways"], "--view 'sideways'"),
    ],
)
def test_bad_fit_input_is_one_line_and_exit_2(tmp_path, capsys, args, message):
    path = tmp_path / "horse.png"
    save_mask(path, _horse_mask())
    assert main(["fit", str(path), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_an_empty_mask_is_one_line_and_exit_2(tmp_path, capsys):
    path = tmp_path / "empty.png"
    atomic_save_png(path, np.zeros((20, 20), np.uint8))
    assert main(["fit", str(path), "--template", "horse"]) == 2
    err = capsys.readouterr().err
    assert "empty" in err and err.count("\n") == 1


def _two_view_project(tmp_path):
    from herdstudio.core.project.disk.io import new_project, save_project

    photos = []
    for name in ("side", "top"):
        photo = tmp_path / f"{name}.png"
        atomic_save_png(photo, np.full((240, 320, 3), 200, np.uint8))
        photos.append(photo)
    project = new_project(photos, axes=["side", "top"], templates="horse")
    view_ids = list(project.views)
    for view_id, axis in zip(view_ids, ("side", "top"), strict=True):
        order = []
        for k in range(3):
            mask = _horse_mask(axis, phase=2 * math.pi * k / 3)
            sid = project.new_id("s")
            project.snapshots[sid] = Snapshot(sid, view_id, mask, (0, 0, 320, 240))
            order.append(sid)
        project.cycles[view_id] = Cycle(
            view_id, tuple(order), "full", 0.0, {}, (), (order[0], order[-1]), "test"
        )
    save_project(project, tmp_path / "herd.herd")
    return tmp_path / "herd.herd"


@pytest.mark.slow
def test_link_fits_what_is_missing_links_and_saves(tmp_path, capsys):
    from herdstudio.core.project.disk.io import load_project

    folder = _two_view_project(tmp_path)
    assert main(["link", str(folder), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert len(summary["fitted"]) == 6 and summary["length"] == 3
    project = load_project(folder)
    assert project.link is not None and len(project.link.costs) == 3
    assert set(project.fits) == set(project.snapshots)
    assert main(["link", str(folder)]) == 0  # nothing to redo: no fit, same link
    assert "fitted" not in capsys.readouterr().out


def test_link_without_two_cycles_is_one_line_and_exit_2(tmp_path, capsys):
    from herdstudio.core.project.disk.io import load_project, save_project

    folder = _two_view_project(tmp_path)
    project = load_project(folder)
    project.cycles.pop(next(iter(project.cycles)))
    save_project(project)
    assert main(["link", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "no motion cycle" in err and err.count("\n") == 1


@pytest.mark.slow
def test_link_json_reports_shift_direction_confidence_method_and_both_costs(tmp_path, capsys):
    from herdstudio.core.project.disk.io import load_project

    folder = _two_view_project(tmp_path)
    assert main(["link", str(folder), "--json", "--method", "report"]) == 0
    summary = json.loads(capsys.readouterr().out)
    for key in ("shift", "direction", "confidence", "ambiguous", "method", "costs"):
        assert key in summary
    assert summary["method"] == "report" and summary["direction"] in ("forward", "reversed")
    assert len(summary["costs"]["forward"]) == len(summary["costs"]["reversed"]) == 3
    assert 0.0 <= summary["confidence"] <= 1.0 and isinstance(summary["ambiguous"], bool)
    assert main(["link", str(folder), "--json"]) == 0  # auto: side and top share x
    summary = json.loads(capsys.readouterr().out)
    assert summary["method"] == "shared" and summary["fitted"] == []
    link = load_project(folder).link
    assert link.method == "shared" and link.costs_reversed == tuple(summary["costs"]["reversed"])
    assert link.confidence == summary["confidence"]

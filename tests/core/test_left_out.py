"""Left out, with a reason: partial cut-outs are found and kept out; every snapshot not in
the cycle says why (excluded by hand, partial, outlier, not chosen by the optimizer)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from factories.export_synth import draw_animal

from herdstudio.core.order import ordering
from herdstudio.core.order.left_out import partial_reasons
from herdstudio.core.project.model import (
    Cycle,
    OrderingConstraints,
    Parameters,
    Project,
    Snapshot,
    View,
)


def herd(sizes=(20, 22, 24, 21, 23, 12), *, half: bool = True) -> Project:
    """Animals at several gait phases and sizes (the last a calf); one cut in half."""
    project = Project(parameters=Parameters(auto_heading=False))
    project.views["v"] = View("v", "/nonexistent.png")
    x = 10
    for i, size in enumerate(sizes):
        mask, _ = draw_animal(i / len(sizes), size)
        sid = f"s{i}"
        project.snapshots[sid] = Snapshot(sid, "v", mask, (x, 10, mask.shape[1], mask.shape[0]))
        x += mask.shape[1] + 10
    if half:
        mask, _ = draw_animal(0.5, 22)
        part = mask[:, : mask.shape[1] // 2]  # the back half: the front hidden behind another
        cols = np.nonzero(part.any(axis=0))[0]
        part = part[:, cols.min() : cols.max() + 1]
        project.snapshots["half"] = Snapshot(
            "half", "v", part, (x, 10, part.shape[1], part.shape[0])
        )
    return project


def test_a_body_cut_in_half_is_partial_and_a_calf_is_not():
    project = herd()
    reasons = partial_reasons([s.mask for s in project.snapshots.values()])
    by_id = dict(zip(project.snapshots, reasons, strict=True))
    assert by_id["half"].startswith("partial")
    assert all(by_id[f"s{i}"] == "" for i in range(6))  # s5, the calf, is small but whole


def test_a_partial_snapshot_is_left_out_with_the_reason_partial():
    project = herd()
    project.cycles["v"] = ordering.compute_cycle(project, "v")
    assert "half" not in project.cycles["v"].order
    reasons = ordering.left_out_reasons(project, "v")
    assert reasons["half"].startswith("partial")
    assert set(project.cycles["v"].order) | set(reasons) == set(project.snapshots)


def test_pinning_a_partial_snapshot_keeps_it_and_the_option_turns_detection_off():
    project = herd()
    project.constraints["v"] = OrderingConstraints(pinned=("half",))
    assert "half" in ordering.compute_cycle(project, "v").order
    project.constraints.clear()
    project.parameters = dataclasses.replace(project.parameters, leave_out_partial=False)
    assert ordering.ordered_left_out(project, "v") == {}


def test_every_left_out_snapshot_has_a_reason():
    project = herd(half=False)
    project.snapshots["s1"] = dataclasses.replace(project.snapshots["s1"], excluded=True)
    ids = ("s0", "s2", "s3", "s4", "s5")
    project.cycles["v"] = Cycle("v", ("s0", "s2", "s3"), "half", 1.0, {}, ("s5",), ("s0", "s3"), "")
    reasons = ordering.left_out_reasons(project, "v")
    assert reasons["s1"] == "excluded by hand"
    assert reasons["s4"] == "not chosen by the optimizer"
    assert reasons["s5"].startswith("outlier")
    assert set(reasons) == set(ids) - {"s0", "s2", "s3"} | {"s1"}


@pytest.mark.slow
def test_order_json_lists_left_out_snapshots_with_reasons(tmp_path, capsys):
    from PIL import Image

    from herdstudio.cli import main
    from herdstudio.core.project.disk.io import save_project

    project = herd()
    project.views["v"] = View("v", str(tmp_path / "photo.png"))
    Image.fromarray(np.full((80, 1200, 3), 200, np.uint8)).save(tmp_path / "photo.png")
    folder = save_project(project, tmp_path / "p.herd")
    assert main(["order", str(folder), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["left_out"]["half"].startswith("partial")
    assert main(["run", str(folder)]) == 0
    capsys.readouterr()
    assert main(["info", str(folder)]) == 0
    assert "left out half: partial" in capsys.readouterr().out

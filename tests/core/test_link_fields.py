"""poses.json carries how the link was found: method, shift, direction, confidence, ambiguity."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest
from factories.export_synth import make_link, synthetic_project

from herdstudio.core.export.folder import export_project


def exported_link(tmp_path, link) -> dict:
    project = synthetic_project(tmp_path / "p", views=(("side", 4, "full"), ("top", 4, "full")))
    project.link = link(project)
    export_project(project, tmp_path / "out", formats=["poses"])
    return json.loads((tmp_path / "out" / "poses.json").read_text())["link"]


def test_poses_json_has_the_link_fields(tmp_path):
    def link(project):
        made = make_link(project, shift=1, reversed_=True)
        return replace(made, method="shared", confidence=0.42, ambiguous=False)

    got = exported_link(tmp_path, link)
    assert got["method"] == "shared" and got["shift"] == 1
    assert got["direction"] == "reversed" and got["reversed"] is True
    assert got["confidence"] == pytest.approx(0.42) and got["ambiguous"] is False
    assert got["compared_along"] == pytest.approx([-1.0, 0.0, 0.0])  # z x y: along x
    assert got["pairs"][0] == [0, 1] and not got["picked_by_hand"]


def test_an_ambiguous_link_says_so_in_poses_json(tmp_path):
    def link(project):
        made = make_link(project, shift=0)
        return replace(made, method="shared", confidence=0.03, ambiguous=True)

    got = exported_link(tmp_path, link)
    assert got["ambiguous"] is True and got["confidence"] == pytest.approx(0.03)
    assert got["direction"] == "forward"

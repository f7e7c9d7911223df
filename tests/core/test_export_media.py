"""Previews (GIF, APNG), frame files, poses.json and the Godot SpriteFrames resource."""

from __future__ import annotations

import json
import re

import pytest
from export_checks import frame_delays
from factories.export_synth import make_link, synthetic_project
from PIL import Image

from herdstudio.core.export.folder import export_project
from herdstudio.core.export.frames import file_stems
from herdstudio.core.export.media import godot_string, rounded_durations


@pytest.mark.parametrize(("speed", "ms"), [(1.0, 100), (2.0, 50), (0.5, 200)])
def test_previews_follow_the_cycle_and_the_speed(tmp_path, speed, ms):
    project = synthetic_project(tmp_path / "p", views=(("side", 6, "half"),))
    export_project(project, tmp_path / "out", formats="gif apng", fps=10, speed=speed)
    for name in ("preview.gif", "preview.apng"):
        frames = frame_delays(tmp_path / "out" / name)
        assert len(frames) == 10  # the half cycle of 6 played 0..5..1
        assert frames == [ms] * 10


def test_two_views_side_by_side_change_whenever_either_view_does(tmp_path):
    project = synthetic_project(tmp_path / "p", views=(("side", 4, "full"), ("top", 3, "full")))
    project.link = make_link(project, shift=0)
    export_project(project, tmp_path / "out", formats=["apng", "gif"], fps=12)
    frames = frame_delays(tmp_path / "out" / "preview.apng")
    # changes at k/4 and k/3 of a 4/12 s period: 0, 1/4, 1/3, 1/2, 2/3, 3/4
    assert len(frames) == 6
    assert sum(frames) == pytest.approx(333, abs=1)
    assert sum(frame_delays(tmp_path / "out" / "preview.gif")) == pytest.approx(330, abs=10)
    with Image.open(tmp_path / "out" / "preview.apng") as image:
        assert image.mode == "RGBA"


def test_rounded_durations_keep_the_total():
    rounded = rounded_durations([100 / 3] * 9, 10)
    assert set(rounded) == {30, 40} and sum(rounded) == 300


def test_frames_are_named_by_view_and_cycle_index(tmp_path):
    project = synthetic_project(tmp_path / "p", views=(("side", 3, "half"), ("top", 2, "full")))
    result = export_project(project, tmp_path / "out", formats=["frames"])
    assert result.files == (
        "frames/side_00.png",
        "frames/side_01.png",
        "frames/side_02.png",
        "frames/top_00.png",
        "frames/top_01.png",
    )
    with Image.open(tmp_path / "out" / "frames" / "side_00.png") as image:
        assert image.mode == "RGBA"


def test_file_stems_are_safe_and_unique():
    stems = file_stems(["side", "../../etc", "Side", "a b", "", "side"])
    assert stems["../../etc"] == "etc"
    assert stems["a b"] == "a_b" and stems[""] == "view"
    assert stems["Side"] == "Side-2"  # case-insensitive file systems
    assert len(set(stems.values())) == len(stems)
    assert all(re.fullmatch(r"[A-Za-z0-9_-]+", s) for s in stems.values())


def test_poses_hold_each_frames_quaternions_template_and_axis(tmp_path):
    project = synthetic_project(tmp_path / "p", views=(("side", 4, "half"), ("top", 3, "full")))
    export_project(project, tmp_path / "out", formats=["poses", "sheet"])
    poses = json.loads((tmp_path / "out" / "poses.json").read_text())
    assert poses["quaternion_order"] == "wxyz"
    side = poses["views"][0]
    assert (side["id"], side["axis"], side["template"], side["kind"]) == (
        "side",
        "side",
        "quadruped",
        "half",
    )
    assert [f["snapshot"] for f in side["frames"]] == list(project.cycles["side"].order)
    first = side["frames"][0]
    assert first["fit"]["joints"]["leg"] == pytest.approx(list(project.fits["side00"].pose["leg"]))
    assert first["file"] == "frames/side_00.png" and first["sheet_frames"] == ["0"]
    assert side["sequence"] == [0, 1, 2, 3, 2, 1]
    assert poses["link"]["views"] == ["side", "top"]


def test_godot_sprite_frames_resource(tmp_path):
    project = synthetic_project(tmp_path / "p", views=(("side", 4, "half"), ("top", 3, "full")))
    export_project(project, tmp_path / "out", formats=["godot"], fps=10)
    text = (tmp_path / "out" / "sprites.tres").read_text()
    assert text.startswith('[gd_resource type="SpriteFrames" load_steps=9 format=3]')
    assert '[ext_resource type="Texture2D" path="sprites.png" id="1_sheet"]' in text
    assert text.count('[sub_resource type="AtlasTexture"') == 7
    assert (tmp_path / "out" / "sprites.png").is_file()
    animations = text.split("animations = ")[1]
    assert '"name": &"side"' in animations and '"name": &"top"' in animations
    # the half cycle is unrolled (Godot has no ping-pong): 6 frames, then the 3 of top
    assert animations.count('"texture"') == 6 + 3
    assert '"speed": 10' in animations
    assert godot_string('a"b\\c\n') == '"a\\"b\\\\c\\n"'


@pytest.mark.parametrize("method", ["dissolve", "morph"])
def test_inbetweens_double_the_frames_and_keep_the_period(tmp_path, method):
    project = synthetic_project(tmp_path / "p", views=(("side", 4, "half"), ("top", 3, "full")))
    project.link = make_link(project, shift=2)
    formats = ["sheet", "poses", "apng"]
    export_project(project, tmp_path / "a", formats=formats, fps=10)
    export_project(project, tmp_path / "b", formats=formats, fps=10, inbetween=method)
    a = json.loads((tmp_path / "a" / "poses.json").read_text())
    b = json.loads((tmp_path / "b" / "poses.json").read_text())
    for va, vb in zip(a["views"], b["views"], strict=True):
        n = len(va["frames"])
        looping = va["kind"] == "full"
        assert len(vb["frames"]) == (2 * n if looping else 2 * n - 1)
        assert len(vb["sequence"]) == 2 * len(va["sequence"])
        assert sum(vb["step_ms"]) == sum(va["step_ms"])
        between = vb["frames"][1]
        assert between["fit"] is None and between["between"]["t"] == 0.5
        # every original frame keeps its place at twice the index, in sync
        assert vb["sequence"][::2] == [2 * i for i in va["sequence"]]
    assert b["period_ms"] == a["period_ms"]
    assert len(frame_delays(tmp_path / "b" / "preview.apng")) > len(
        frame_delays(tmp_path / "a" / "preview.apng")
    )

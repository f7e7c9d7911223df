"""sprites.png + sprites.json: Aseprite hash layout, tags, durations, and pixels that match."""

from __future__ import annotations

import json

import numpy as np
import pytest
from factories.export_synth import make_link, synthetic_project
from PIL import Image

from herdstudio.core.animate.playback import Playback, Track
from herdstudio.core.animate.sprites import build_all_sprites
from herdstudio.core.export.folder import export_project
from herdstudio.core.export.sheet import pack_sheet, plan_tag, sheet_json

FRAME_KEYS = {"frame", "rotated", "trimmed", "spriteSourceSize", "sourceSize", "duration"}
META_KEYS = {"app", "version", "image", "format", "size", "scale", "frameTags"}


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sheet")
    project = synthetic_project(folder / "photos", views=(("side", 6, "half"), ("top", 5, "full")))
    project.link = make_link(project, shift=0)
    export_project(project, folder / "out", formats=["sheet", "frames", "poses"], fps=10)
    return folder / "out"


def load(folder):
    data = json.loads((folder / "sprites.json").read_text())
    sheet = np.asarray(Image.open(folder / "sprites.png").convert("RGBA"))
    poses = json.loads((folder / "poses.json").read_text())
    return data, sheet, poses


def test_layout_is_aseprite_hash_with_index_keys(exported):
    data, sheet, _ = load(exported)
    assert set(data) == {"frames", "meta"}
    assert set(data["meta"]) >= META_KEYS
    assert data["meta"]["image"] == "sprites.png" and data["meta"]["format"] == "RGBA8888"
    assert data["meta"]["size"] == {"w": sheet.shape[1], "h": sheet.shape[0]}
    assert list(data["frames"]) == [str(i) for i in range(len(data["frames"]))]
    for frame in data["frames"].values():
        assert set(frame) >= FRAME_KEYS
        assert frame["rotated"] is False and isinstance(frame["duration"], int)


def test_one_tag_per_view_covering_its_frames(exported):
    data, _, _ = load(exported)
    tags = data["meta"]["frameTags"]
    assert [t["name"] for t in tags] == ["side", "top"]
    assert [t["direction"] for t in tags] == ["pingpong", "forward"]
    assert (tags[0]["from"], tags[0]["to"]) == (0, 5)
    assert (tags[1]["from"], tags[1]["to"]) == (6, 10)
    assert tags[-1]["to"] == len(data["frames"]) - 1


def test_durations_follow_fps_and_both_tags_last_one_period(exported):
    data, _, _ = load(exported)
    frames = data["frames"]
    side = [frames[str(i)]["duration"] for i in range(6)]
    top = [frames[str(i)]["duration"] for i in range(6, 11)]
    assert all(d == 100 for d in side)  # 10 fps
    ping_period = sum(side) + sum(side[1:-1])  # played 0..5..1
    assert ping_period == sum(top) == 1000


def test_rectangles_lie_in_the_sheet_and_hold_the_frame_files(exported):
    data, sheet, poses = load(exported)
    height, width = sheet.shape[:2]
    files = {
        key: f["file"] for v in poses["views"] for f in v["frames"] for key in f["sheet_frames"]
    }
    assert set(files) == set(data["frames"])
    for key, entry in data["frames"].items():
        r, s, size = entry["frame"], entry["spriteSourceSize"], entry["sourceSize"]
        assert (
            r["x"] >= 0 and r["x"] + r["w"] <= width and r["y"] >= 0 and r["y"] + r["h"] <= height
        )
        assert (r["w"], r["h"]) == (s["w"], s["h"])
        frame = np.asarray(Image.open(exported / files[key]).convert("RGBA"))
        assert frame.shape[:2] == (size["h"], size["w"])
        under = sheet[r["y"] : r["y"] + r["h"], r["x"] : r["x"] + r["w"]]
        inside = frame[s["y"] : s["y"] + s["h"], s["x"] : s["x"] + s["w"]]
        assert np.array_equal(under, inside)
        rest = frame.copy()
        rest[s["y"] : s["y"] + s["h"], s["x"] : s["x"] + s["w"]] = 0
        assert not rest[..., 3].any()  # trimming cut only transparent pixels


def test_source_size_and_pivot_are_constant_within_a_tag(exported):
    data, _, _ = load(exported)
    for tag in data["meta"]["frameTags"]:
        entries = [data["frames"][str(i)] for i in range(tag["from"], tag["to"] + 1)]
        assert len({json.dumps(e["sourceSize"]) for e in entries}) == 1
        assert len({json.dumps(e["pivot"]) for e in entries}) == 1
        assert all(0 <= e["pivot"]["x"] <= 1 and 0 <= e["pivot"]["y"] <= 1 for e in entries)
    assert [s["name"] for s in data["meta"]["slices"]] == ["side pivot", "top pivot"]


def test_a_link_that_starts_mid_pingpong_gets_an_explicit_forward_tag(tmp_path):
    project = synthetic_project(tmp_path, views=(("a", 4, "full"), ("b", 4, "half")))
    project.link = make_link(project, shift=2)
    pb = Playback.from_project(project, fps=8)
    tag = plan_tag(pb, "b")
    assert tag.direction == "forward"
    assert tag.frames == pb.sequence("b") and len(tag.frames) == 6
    sets = build_all_sprites(project)
    sheet = pack_sheet(sets, pb)
    data = sheet_json(sheet, sets)
    b_frames = [f for f in sheet.frames if f.view == "b"]
    assert len(b_frames) == 6 and len({f.rect for f in b_frames}) == 4  # shared rectangles
    assert data["meta"]["frameTags"][1] == {"name": "b", "from": 4, "to": 9, "direction": "forward"}


def test_pingpong_from_the_far_end_stays_pingpong():
    pb = Playback([Track("a", tuple("wxyz"), "full"), Track("b", tuple("pqr"), "half")])
    reversed_start = Playback(
        pb.tracks, sync={"b": type(pb.sync["b"])(start=2, direction=1)}, fps=pb.fps
    )
    tag = plan_tag(reversed_start, "b")
    assert (tag.frames, tag.direction) == ((2, 1, 0), "pingpong")


def test_wide_views_wrap_into_shelves(tmp_path):
    project = synthetic_project(tmp_path, views=(("side", 8, "full"),))
    sets = build_all_sprites(project)
    pb = Playback.from_project(project)
    width = sets["side"].size[0]
    sheet = pack_sheet(sets, pb, trim=False, max_width=3 * width + 4)
    assert sheet.image.shape[1] <= 3 * width + 4
    assert len({f.rect[1] for f in sheet.frames}) == 3  # 8 frames on 3 shelves

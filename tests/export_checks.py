"""Checks any export folder must pass (used on synthetic exports and on the example's)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image


def frame_delays(path: Path) -> list[int]:
    """The delay of every frame of a GIF or APNG, in ms, as Pillow reads them."""
    with Image.open(path) as image:
        out = []
        for k in range(image.n_frames):
            image.seek(k)
            out.append(image.info["duration"])
        return out


def rgba(path: Path) -> np.ndarray:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGBA"))


def check_sheet(folder: Path) -> dict:
    """sprites.json matches sprites.png and the frame files; returns the JSON."""
    data = json.loads((folder / "sprites.json").read_text(encoding="utf-8"))
    poses = json.loads((folder / "poses.json").read_text(encoding="utf-8"))
    sheet = rgba(folder / data["meta"]["image"])
    height, width = sheet.shape[:2]
    assert data["meta"]["size"] == {"w": width, "h": height}
    assert list(data["frames"]) == [str(i) for i in range(len(data["frames"]))]
    files = {k: f["file"] for v in poses["views"] for f in v["frames"] for k in f["sheet_frames"]}
    assert set(files) == set(data["frames"])
    for key, entry in data["frames"].items():
        r, s = entry["frame"], entry["spriteSourceSize"]
        assert (
            r["x"] >= 0 and r["y"] >= 0 and r["x"] + r["w"] <= width and r["y"] + r["h"] <= height
        )
        frame = rgba(folder / files[key])
        assert frame.shape[:2] == (entry["sourceSize"]["h"], entry["sourceSize"]["w"])
        under = sheet[r["y"] : r["y"] + r["h"], r["x"] : r["x"] + r["w"]]
        assert np.array_equal(under, frame[s["y"] : s["y"] + s["h"], s["x"] : s["x"] + s["w"]])
    tags = data["meta"]["frameTags"]
    assert [t["name"] for t in tags] == [v["id"] for v in poses["views"]]
    for tag, view in zip(tags, poses["views"], strict=True):
        expected = "pingpong" if view["kind"] == "half" and len(view["frames"]) >= 3 else None
        if expected and tag["direction"] == "pingpong":
            assert tag["to"] - tag["from"] + 1 == len(view["frames"])
        elif view["kind"] == "full":
            assert tag["direction"] == "forward"
    return data


def check_previews(folder: Path) -> None:
    """GIF and APNG: one period, frame changes and durations as the poses' timing says."""
    poses = json.loads((folder / "poses.json").read_text(encoding="utf-8"))
    period = poses["period_ms"]
    changes = set()
    for view in poses["views"]:
        t = 0
        for ms in view["step_ms"]:
            changes.add(round(t))
            t += ms
    for name, unit in (("preview.gif", 10), ("preview.apng", 1)):
        durations = frame_delays(folder / name)
        assert len(durations) == len(changes), (name, durations)
        assert abs(sum(durations) - period) <= unit, (name, sum(durations), period)

"""Tone matching keeps every animal's coat: lightness only, and only where coats are alike."""

from __future__ import annotations

import json

import cv2
import numpy as np
from factories.export_synth import synthetic_project

from herdstudio.cli import main
from herdstudio.core.animate.sprite_set import Sprite
from herdstudio.core.animate.tone import (
    coat_of,
    coats_alike,
    color_change,
    match_cycle_colors,
    opaque_lab,
)
from herdstudio.core.project.disk.io import load_project, save_project

WHITE, BROWN = (236, 232, 222), (132, 88, 56)


def flat(rgb: tuple[int, int, int], size: int = 24) -> np.ndarray:
    rgba = np.zeros((size, size, 4), np.uint8)
    rgba[4:-4, 4:-4] = (*rgb, 255)
    return rgba


def two_coat_project(tmp_path, *, light: tuple[float, ...] = (1.0,)):
    """The synthetic herd with its animals painted white and brown in turn (noise kept),
    each under the light ``light[k % len(light)]``."""
    project = synthetic_project(tmp_path / "photos", sizes=(16, 18))
    path = project.image_path("side")
    photo = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB).astype(np.float32)
    rng = np.random.default_rng(1)
    for k, snap in enumerate(project.snapshots_of("side")):
        x, y, w, h = snap.bbox
        region = photo[y : y + h, x : x + w]
        coat = np.array(WHITE if k % 2 == 0 else BROWN, np.float32)
        noise = rng.normal(0, 4, (int(snap.mask.sum()), 3))
        region[snap.mask] = np.clip((coat + noise) * light[k % len(light)], 0, 255)
    cv2.imwrite(str(path), cv2.cvtColor(photo.astype(np.uint8), cv2.COLOR_RGB2BGR))
    return save_project(project, tmp_path / "p.herd"), photo.astype(np.uint8)


def sheet_frames(folder) -> list[np.ndarray]:
    """The frames of ``sprites.png`` as ``sprites.json`` (Aseprite) places them."""
    sheet = cv2.cvtColor(cv2.imread(str(folder / "sprites.png"), -1), cv2.COLOR_BGRA2RGBA)
    doc = json.loads((folder / "sprites.json").read_text())
    frames = doc["frames"]
    entries = frames.values() if isinstance(frames, dict) else frames
    out = []
    for entry in entries:
        r = entry["frame"]
        out.append(sheet[r["y"] : r["y"] + r["h"], r["x"] : r["x"] + r["w"]])
    return out


def cut_out_lab(photo: np.ndarray, snap) -> np.ndarray:
    """Mean CIELAB of the photo's pixels under a snapshot's mask (its cut-out)."""
    x, y, w, h = snap.bbox
    rgba = np.dstack([photo[y : y + h, x : x + w], snap.mask.astype(np.uint8) * 255])
    return opaque_lab(rgba).mean(axis=0)


def test_a_two_coat_herd_keeps_both_coats_through_export(tmp_path):
    saved, photo = two_coat_project(tmp_path, light=(1.0, 1.0, 0.9, 0.9))
    out = tmp_path / "out"
    assert main(["export", str(saved), str(out), "--formats", "sheet"]) == 0
    project = load_project(saved)
    order = project.cycles["side"].order
    frames = sheet_frames(out)
    assert len(frames) == len(order)
    lightness = []
    for sid, frame in zip(order, frames, strict=True):
        expected = cut_out_lab(photo, project.snapshots[sid])
        got = opaque_lab(frame).mean(axis=0)
        assert np.linalg.norm(got - expected) <= 5.0, sid  # the ΔE target
        lightness.append(got[0])
    assert max(lightness) - min(lightness) > 30  # white ones stay white, brown ones brown


def test_unlike_coats_are_not_alike_and_are_left_as_they_are():
    pairs = [(WHITE, BROWN), ((40, 40, 40), (220, 220, 220))]
    for a, b in pairs:
        sprites = [Sprite("a", flat(a)), Sprite("b", flat(b))]
        assert not coats_alike([coat_of(s.rgba) for s in sprites])
        matched = match_cycle_colors(sprites)
        assert all(m.rgba is s.rgba for m, s in zip(matched, sprites, strict=True))


def test_one_coat_in_unlike_light_is_matched_in_lightness_only():
    darker = tuple(int(v * 0.8) for v in BROWN)
    sprites = [Sprite("a", flat(BROWN)), Sprite("b", flat(darker))]  # type: ignore[arg-type]
    assert coats_alike([coat_of(s.rgba) for s in sprites])
    matched = match_cycle_colors(sprites)
    before = [opaque_lab(s.rgba).mean(axis=0) for s in sprites]
    after = [opaque_lab(s.rgba).mean(axis=0) for s in matched]
    assert abs(after[0][0] - after[1][0]) < 0.5  # lightness evened out
    assert abs(before[0][0] - before[1][0]) > 5
    for b, a in zip(before, after, strict=True):
        # a* and b* as they were (up to the 8-bit round trip)
        assert np.allclose(a[1:], b[1:], atol=1.5)


def test_color_change_is_zero_for_the_same_pixels_and_grows_with_a_shift():
    rgba = flat(BROWN)
    assert color_change(rgba, rgba) == (0.0, 0.0)
    mean, hist = color_change(rgba, flat(WHITE))
    assert mean > 40 and hist > 40

"""Readable output: --scale, --min-height, padding, trim; tone matching on by default."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from factories.export_synth import synthetic_project

from herdstudio.cli import main
from herdstudio.core.animate.sprites import build_sprites
from herdstudio.core.errors import ExportError
from herdstudio.core.export.readable import readable_sprites
from herdstudio.core.project.disk.io import save_project

TONE_BOUND = 3.0
"""Largest spread (max - min) of the frames' mean CIELAB lightness (0-255) once matched."""


def read_frames(folder) -> list[np.ndarray]:
    paths = sorted((folder / "frames").glob("*.png"))
    return [
        cv2.cvtColor(cv2.imread(str(p), cv2.IMREAD_UNCHANGED), cv2.COLOR_BGRA2RGBA) for p in paths
    ]


def lightness_spread(frames: list[np.ndarray]) -> float:
    means = []
    for rgba in frames:
        lab = cv2.cvtColor(np.ascontiguousarray(rgba[..., :3]), cv2.COLOR_RGB2LAB)
        means.append(float(lab[..., 0][rgba[..., 3] > 127].mean()))
    return max(means) - min(means)


@pytest.fixture
def saved(tmp_path):
    project = synthetic_project(tmp_path / "photos", sizes=(12, 14))
    return save_project(project, tmp_path / "p.herd")


def test_scale_3_gives_frames_three_times_the_size_with_the_same_alpha_footprint(saved, tmp_path):
    assert main(["export", str(saved), str(tmp_path / "x1"), "--formats", "frames", "sheet"]) == 0
    assert main(["export", str(saved), str(tmp_path / "x3"), "--scale", "3"]) == 0
    small, big = read_frames(tmp_path / "x1"), read_frames(tmp_path / "x3")
    assert len(small) == len(big) > 0
    for a, b in zip(small, big, strict=True):
        assert b.shape[:2] == (3 * a.shape[0], 3 * a.shape[1])
        assert np.array_equal(b[1::3, 1::3, 3] > 0, a[..., 3] > 0)
        assert int((b[..., 3] > 0).sum()) == 9 * int((a[..., 3] > 0).sum())


def test_min_height_scales_a_small_herd_up(saved, tmp_path):
    assert main(["export", str(saved), str(tmp_path / "x1"), "--formats", "frames"]) == 0
    assert read_frames(tmp_path / "x1")[0].shape[0] < 60  # a 40-px herd
    out = tmp_path / "tall"
    assert main(["export", str(saved), str(out), "--min-height", "200", "--trim"]) == 0
    frames = read_frames(out)
    assert all(f.shape[0] >= 200 for f in frames)
    assert len({f.shape for f in frames}) == 1


def test_trim_and_padding_move_the_anchor_with_the_frames(tmp_path):
    project = synthetic_project(tmp_path, sizes=(12, 14))
    sprites = build_sprites(project, "side")
    trimmed = readable_sprites(sprites, trim=True, padding=4)
    union = np.zeros(trimmed.sprites[0].rgba.shape[:2], bool)
    for s in trimmed.sprites:
        union |= s.rgba[..., 3] > 0
    rows, cols = np.nonzero(union)
    assert rows.min() == cols.min() == 4
    assert rows.max() == union.shape[0] - 5 and cols.max() == union.shape[1] - 5
    # the anchor moves with the crop: same place relative to the animals
    old = sprites.sprites[0].rgba[..., 3] > 0
    oy, ox = np.nonzero(old)
    dx, dy = sprites.anchor_xy[0] - ox.min(), sprites.anchor_xy[1] - oy.min()
    ny, nx = np.nonzero(trimmed.sprites[0].rgba[..., 3] > 0)
    assert trimmed.anchor_xy[0] - nx.min() == pytest.approx(dx, abs=1e-3)
    assert trimmed.anchor_xy[1] - ny.min() == pytest.approx(dy, abs=1e-3)
    with pytest.raises(ExportError, match="scale"):
        readable_sprites(sprites, scale=0)


def test_smooth_scaling_keeps_edges_free_of_dark_fringes(tmp_path):
    project = synthetic_project(tmp_path, sizes=(12, 14))
    sprites = build_sprites(project, "side")
    big = readable_sprites(sprites, scale=2.5, resample="smooth").sprites[0].rgba
    edge = (big[..., 3] > 20) & (big[..., 3] < 235)
    inside = big[..., 3] >= 235
    assert big[..., :3][edge].mean() > 0.6 * big[..., :3][inside].mean()


def _uneven_brightness(tmp_path):
    """A herd whose animals stand in light of very different brightness."""
    project = synthetic_project(tmp_path / "photos", sizes=(16, 18))
    path = project.image_path("side")
    photo = cv2.imread(str(path)).astype(np.float32)
    for k, snap in enumerate(project.snapshots_of("side")):
        x, y, w, h = snap.bbox
        gain = (1.25, 0.8, 1.15, 0.9, 1.05, 0.85)[k % 6]  # one coat, unlike light
        region = photo[y : y + h, x : x + w]
        region[snap.mask] = np.clip(region[snap.mask] * gain, 0, 255)
    cv2.imwrite(str(path), photo.astype(np.uint8))
    return save_project(project, tmp_path / "p.herd")


def test_frames_of_unlike_brightness_export_with_matched_tone(tmp_path):
    saved = _uneven_brightness(tmp_path)
    assert main(["export", str(saved), str(tmp_path / "on"), "--formats", "frames"]) == 0
    off = tmp_path / "off"
    assert main(["export", str(saved), str(off), "--formats", "frames", "--no-match-colours"]) == 0
    matched, raw = read_frames(tmp_path / "on"), read_frames(off)
    assert lightness_spread(raw) > 30
    assert lightness_spread(matched) < TONE_BOUND
    # with the option off the frames are the cut-outs as they are in the photo
    from herdstudio.core.project.disk.io import load_project

    plain = build_sprites(load_project(saved), "side", match_colors=False)
    for frame, sprite in zip(raw, plain.sprites, strict=True):
        assert np.array_equal(frame, sprite.rgba)


def test_one_body_size_by_default_photo_sizes_as_an_option(saved, tmp_path):
    assert main(["export", str(saved), str(tmp_path / "one"), "--photo-sizes"]) == 0
    assert main(["export", str(saved), str(tmp_path / "norm"), "--formats", "frames"]) == 0

    def areas(folder):
        return [int((f[..., 3] > 127).sum()) for f in read_frames(folder)]

    one, norm = areas(tmp_path / "one"), areas(tmp_path / "norm")
    assert max(norm) / min(norm) < max(one) / min(one)

"""Sprites: cut-outs with the mask as alpha, one canvas per view, common scale and anchor."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from factories.export_synth import draw_animal, synthetic_project

from herdstudio.core.animate.canvas import feather_alpha
from herdstudio.core.animate.sprite_set import Sprite, sprites_inputs
from herdstudio.core.animate.sprites import build_sprites, ground_anchor
from herdstudio.core.animate.tone import match_cycle_colors
from herdstudio.core.errors import ExportError
from herdstudio.core.project.model import Cycle, Fit, Parameters, Project, Snapshot, View


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max((a | b).sum(), 1))


def same_animal_project(sizes: list[float], *, fits: bool) -> tuple[Project, np.ndarray]:
    """One animal shape at several sizes and places in one photo."""
    photo = np.full((200, int(sum(3.2 * s + 10 for s in sizes)) + 40, 3), 200, np.uint8)
    project = Project(parameters=Parameters(feather=0.0))
    project.views["v"] = View("v", "/nonexistent.png")
    x = 10
    for i, size in enumerate(sizes):
        mask, (cx, cy) = draw_animal(0.2, size)
        h, w = mask.shape
        y = 20 + 7 * i
        photo[y : y + h, x : x + w][mask] = (90, 60, 30)
        sid = f"s{i}"
        project.snapshots[sid] = Snapshot(sid, "v", mask, (x, y, w, h))
        if fits:
            project.fits[sid] = Fit(
                sid, "t", {}, {"tx": x + cx, "ty": y + cy, "scale": size}, 1, ""
            )
        x += w + 10
    order = tuple(project.snapshots)
    project.cycles["v"] = Cycle("v", order, "full", 0, {}, (), (order[0], order[-1]), "")
    return project, photo


@pytest.mark.parametrize(("fits", "anchor"), [(True, "auto"), (False, "auto"), (False, "ground")])
def test_one_canvas_common_scale_and_anchor_remove_jitter(fits, anchor):
    project, photo = same_animal_project([30, 40, 50], fits=fits)
    sprites = build_sprites(project, "v", photo=photo, normalize_size=True, anchor=anchor)
    assert sprites.anchor_source == ("ground" if anchor == "ground" else "body")
    assert not sprites.doubtful
    assert sprites.snapshot_ids == ("s0", "s1", "s2")
    assert len({s.rgba.shape for s in sprites.sprites}) == 1
    masks = [s.rgba[..., 3] > 127 for s in sprites.sprites]
    # three individuals of different sizes and places now overlay as one animal
    assert iou(masks[0], masks[1]) > 0.85 and iou(masks[1], masks[2]) > 0.85
    if anchor == "ground":  # the feet stand on the anchor's ground line
        for mask in masks:
            assert abs(ground_anchor(mask)[1] - sprites.anchor_xy[1]) <= 1.0


def test_without_scale_normalisation_sizes_are_kept():
    project, photo = same_animal_project([14, 28], fits=True)
    sprites = build_sprites(project, "v", photo=photo, normalize_size=False)
    areas = [int((s.rgba[..., 3] > 127).sum()) for s in sprites.sprites]
    assert areas[1] / areas[0] == pytest.approx(4.0, rel=0.1)


def test_a_single_frame_is_the_exact_cutout():
    project, photo = same_animal_project([20], fits=False)
    sprites = build_sprites(project, "v", photo=photo, feather=0.0)
    snap = project.snapshots["s0"]
    rgba = sprites.sprites[0].rgba
    ys, xs = np.nonzero(rgba[..., 3])
    my, mx = np.nonzero(snap.mask)
    tight = (slice(my.min(), my.max() + 1), slice(mx.min(), mx.max() + 1))
    placed = rgba[ys.min() : ys.max() + 1, xs.min() : xs.max() + 1]
    assert np.array_equal(placed[..., 3] == 255, snap.mask[tight])
    assert (rgba[..., 3] > 0).sum() == snap.mask.sum()
    x, y, w, h = snap.bbox
    source = photo[y : y + h, x : x + w][tight]
    assert np.array_equal(placed[..., :3][snap.mask[tight]], source[snap.mask[tight]])


def test_flipped_snapshots_are_mirrored_to_face_the_heading(tmp_path):
    project = synthetic_project(tmp_path, views=(("side", 4, "full"),))
    sprites = build_sprites(project, "side")
    for sprite in sprites.sprites:  # the head (top right) is on the right in every frame
        alpha = sprite.rgba[..., 3] > 127
        upper = alpha[: alpha.shape[0] // 3]
        half = upper.shape[1] // 2
        assert upper[:, half:].sum() > upper[:, :half].sum()
    assert project.snapshots["side01"].flipped


def test_feathering_softens_the_edge_inside_the_mask():
    mask = np.zeros((40, 40), np.float32)
    mask[10:30, 10:30] = 1
    soft = feather_alpha(mask, 2.0)
    assert soft[20, 20] == 1.0
    assert 0 < soft[10, 20] < 0.5 and 0 < soft[12, 20] < 1
    assert np.all(soft[mask == 0] == 0)
    assert np.array_equal(feather_alpha(mask, 0.0), mask)


def test_missing_photo_gives_silhouettes(tmp_path):
    project = synthetic_project(tmp_path, views=(("side", 3, "half"),), write_photos=False)
    sprites = build_sprites(project, "side")
    assert sprites.source == "silhouette"
    assert all((s.rgba[..., 3] > 127).sum() > 100 for s in sprites.sprites)


def test_photo_alpha_multiplies_the_mask(tmp_path):
    project, photo = same_animal_project([20], fits=False)
    rgba = np.dstack([photo, np.full(photo.shape[:2], 255, np.uint8)])
    x, y, w, h = project.snapshots["s0"].bbox
    rgba[y : y + h, x : x + w // 2, 3] = 0  # the photo itself hides the left half
    sprite = build_sprites(project, "v", photo=rgba, feather=0).sprites[0].rgba
    alpha = sprite[..., 3] > 127
    assert 0 < alpha.sum() < 0.7 * project.snapshots["s0"].mask.sum()


def test_max_side_caps_the_canvas():
    project, photo = same_animal_project([30, 40], fits=True)
    sprites = build_sprites(project, "v", photo=photo, max_side=64)
    assert max(sprites.size) <= 64
    assert sprites.scale < 1


def test_color_matching_moves_each_sprite_toward_the_cycle_mean():
    base = np.zeros((20, 20, 4), np.uint8)
    base[5:15, 5:15] = (100, 100, 100, 255)
    bright = base.copy()
    bright[5:15, 5:15, :3] = 135  # the same grey coat in brighter light
    matched = match_cycle_colors([Sprite("a", base), Sprite("b", bright)])
    means = [float(s.rgba[5:15, 5:15, :3].mean()) for s in matched]
    assert abs(means[0] - means[1]) < 5
    assert np.array_equal(matched[0].rgba[..., 3], base[..., 3])
    assert np.all(matched[0].rgba[0, 0] == 0)


def test_color_matching_keeps_the_placement_for_overlays():
    base = np.zeros((20, 20, 4), np.uint8)
    base[5:15, 5:15] = (100, 100, 100, 255)
    bright = base.copy()
    bright[5:15, 5:15, :3] = 135
    transform = (2.0, 3.0, 4.0, False)
    matched = match_cycle_colors([Sprite("a", base, transform=transform), Sprite("b", bright)])
    assert matched[0].transform == transform
    assert not np.array_equal(matched[0].rgba, base)


def test_inputs_fingerprint_follows_what_the_sprites_depend_on(tmp_path):
    project = synthetic_project(tmp_path, views=(("side", 3, "half"),))
    before = sprites_inputs(project, "side")
    assert sprites_inputs(project, "side") == before
    snap = project.snapshots["side00"]
    mask = snap.mask.copy()
    mask[0, 0] = not mask[0, 0]
    project.snapshots["side00"] = dataclasses.replace(snap, mask=mask)
    assert sprites_inputs(project, "side") != before
    assert sprites_inputs(project, "side", feather=3.0) != sprites_inputs(project, "side")


def test_unknown_or_empty_views_are_reported():
    project, photo = same_animal_project([20], fits=False)
    with pytest.raises(ExportError, match="no view"):
        build_sprites(project, "nope", photo=photo)
    project.views["w"] = View("w", "x.png")
    with pytest.raises(ExportError, match="no snapshots"):
        build_sprites(project, "w", photo=photo)


def test_a_bbox_partly_outside_the_photo_is_padded():
    project, photo = same_animal_project([20], fits=False)
    snap = project.snapshots["s0"]
    x, y, w, h = snap.bbox
    project.snapshots["s0"] = dataclasses.replace(snap, bbox=(-5, y, w, h))
    sprite = build_sprites(project, "v", photo=photo).sprites[0]
    assert sprite.rgba[..., 3].any()


def test_a_flipped_fit_lands_on_the_same_anchor_to_the_pixel():
    """The same animal twice, once mirrored in the photo (flipped), fitted via posing."""
    from herdstudio.core.pose.kinematics import Placement
    from herdstudio.core.pose.posing import photo_placement

    mask, (cx, cy) = draw_animal(0.3, 24)
    h, w = mask.shape
    photo = np.full((h + 20, 2 * w + 30, 3), 200, np.uint8)
    project = Project(parameters=Parameters(feather=0.0))
    project.views["v"] = View("v", "/nonexistent.png")
    for i, (x, flipped) in enumerate(((10, False), (w + 20, True))):
        placed = mask[:, ::-1] if flipped else mask
        photo[10 : 10 + h, x : x + w][placed] = (90, 60, 30)
        snap = Snapshot(f"s{i}", "v", placed, (x, 10, w, h), flipped=flipped)
        project.snapshots[snap.id] = snap
        local = Placement(cx, cy, 24.0, False)  # on the oriented mask: the same for both
        placement = photo_placement(snap, local).as_dict()
        project.fits[snap.id] = Fit(snap.id, "t", {}, placement, 1.0, "")
    project.cycles["v"] = Cycle("v", ("s0", "s1"), "full", 0, {}, (), ("s0", "s1"), "")
    sprites = build_sprites(project, "v", photo=photo)
    a, b = (s.rgba for s in sprites.sprites)
    assert np.array_equal(a[..., 3], b[..., 3])
    assert np.array_equal(a, b)


def test_one_body_size_is_the_default_and_a_saved_choice_is_kept(tmp_path):
    import json

    from herdstudio.core.project.disk.io import load_project, save_project

    project = synthetic_project(tmp_path / "photos", views=(("side", 3, "half"),))
    assert project.parameters.normalize_size
    folder = save_project(project, tmp_path / "p.herd")
    doc = json.loads((folder / "project.json").read_text())
    doc["parameters"]["normalize_size"] = False  # saved by a version whose default was off
    (folder / "project.json").write_text(json.dumps(doc))
    assert load_project(folder).parameters.normalize_size is False
    del doc["parameters"]["normalize_size"]  # older still: scaled to the median fit scale
    (folder / "project.json").write_text(json.dumps(doc))
    assert load_project(folder).parameters.normalize_size is True

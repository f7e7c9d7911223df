"""The project folder: round trips, layout, copying photos in, migration, save checks."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from factories.project_samples import project_state, sample_project, tree_digest, write_photos

from herdstudio.core.errors import (
    ImageError,
    ProjectError,
    ProjectFileError,
    ProjectFormatError,
    ProjectReferenceError,
)
from herdstudio.core.project.disk.io import load_project, new_project, save_project
from herdstudio.core.project.model import (
    RESULT_FIELDS,
    TABLE_FIELDS,
    VALUE_FIELDS,
    Distances,
    Parameters,
    Snapshot,
)


@pytest.fixture
def photos(tmp_path):
    return write_photos(tmp_path / "photos")


@pytest.fixture
def saved(tmp_path, photos):
    project = sample_project(photos)
    save_project(project, tmp_path / "gallop.herd")
    return project


def test_round_trip_of_two_views_snapshots_and_results(tmp_path, photos):
    project = sample_project(photos)
    before = project_state(project)
    folder = save_project(project, tmp_path / "gallop.herd")
    assert folder == (tmp_path / "gallop.herd").absolute() == project.folder
    loaded = load_project(folder)
    assert loaded.folder == folder
    assert project_state(loaded) == before == project_state(project)
    assert list(loaded.snapshots) == list(project.snapshots)  # display order kept
    assert loaded.snapshots["s02"].mask.dtype == bool
    assert loaded.views["view01"].axis == (0.0, 1.0, 0.25)
    assert loaded.cycles["view01"].cost == float("inf")


def test_layout_on_disk(saved):
    folder = saved.folder
    names = sorted(tree_digest(folder))
    assert "project.json" in names
    assert {"images/side_photo.jpg", "images/top.png"} <= set(names)
    masks = [n for n in names if n.startswith("masks/")]
    assert len(masks) == len(saved.snapshots) and all(n.endswith(".png") for n in masks)
    assert [n for n in names if n.startswith("results/")] == [
        n for n in names if n.startswith("results/distances-side-") and n.endswith(".npy")
    ]
    text = (folder / "project.json").read_text()
    document = json.loads(text)
    assert document["schema_version"] == 2
    assert text.endswith("}\n") and '\n  "constraints": {' in text
    assert list(document) == sorted(document)
    assert '"bbox": [5, 4, 30, 24]' in text  # short arrays on one line, no huge inline arrays
    assert max(len(line) for line in text.splitlines()) <= 100


def test_saving_copies_photos_in_and_points_the_views_at_them(saved, photos):
    assert saved.views["side"].image == "images/side_photo.jpg"
    assert (saved.folder / "images" / "top.png").read_bytes() == photos[1].read_bytes()


def test_saving_twice_changes_nothing(saved):
    before = tree_digest(saved.folder)
    save_project(saved)
    assert tree_digest(saved.folder) == before


def test_unreferenced_masks_and_matrices_are_removed(saved):
    del saved.snapshots["s04"]
    saved.snapshots["s01"] = replace(saved.snapshots["s01"], mask=~saved.snapshots["s01"].mask)
    save_project(saved)
    names = tree_digest(saved.folder)
    assert not [n for n in names if n.startswith("masks/s04-")]
    assert len([n for n in names if n.startswith("masks/s01-")]) == 1
    # the distances referred to s04: a stale result is not saved
    assert not [n for n in names if n.startswith("results/")]
    loaded = load_project(saved.folder)
    assert "side" not in loaded.distances
    assert project_state(loaded)["snapshots"] == project_state(saved)["snapshots"]


def test_results_and_constraints_that_refer_to_deleted_snapshots_are_not_saved(saved):
    del saved.snapshots["s01"]
    save_project(saved)
    loaded = load_project(saved.folder)
    assert "s01" not in loaded.fits and "side" not in loaded.cycles
    constraints = loaded.constraints["side"]
    assert (constraints.extremes, constraints.pinned) == (None, ("s02",))
    assert loaded.link is not None  # refers to views only


def test_save_as_copies_the_photos_to_the_new_folder(saved, tmp_path):
    state = project_state(saved)
    old_folder = saved.folder
    new_folder = save_project(saved, tmp_path / "copy.herd")
    assert saved.folder == new_folder != old_folder
    assert project_state(load_project(new_folder)) == state
    assert project_state(load_project(old_folder)) == state


def test_name_clash_in_images_keeps_both_photos(tmp_path, photos):
    other = tmp_path / "elsewhere"
    other.mkdir()
    clash = other / "top.png"
    clash.write_bytes(photos[0].read_bytes())  # same name as photos[1], other content
    project = new_project([photos[1], clash])
    save_project(project, tmp_path / "p.herd")
    images = {v.image for v in project.views.values()}
    assert len(images) == 2 and "images/top.png" in images
    loaded = load_project(tmp_path / "p.herd")
    assert [load_bytes(loaded, v) for v in loaded.views] == [
        photos[1].read_bytes(),
        photos[0].read_bytes(),
    ]


def load_bytes(project, view_id):
    return project.image_path(view_id).read_bytes()


def test_custom_template_file_is_copied_in(tmp_path, photos):
    template = tmp_path / "my horse.json"
    template.write_text('{"name": "my horse"}\n')
    project = new_project(photos[:1], templates=str(template))
    save_project(project, tmp_path / "p.herd")
    assert project.views["side"].template == "templates/my_horse.json"
    assert load_project(tmp_path / "p.herd").views["side"].template == "templates/my_horse.json"


def test_empty_mask_survives_a_round_trip(saved):
    snap = saved.snapshots["t01"]
    saved.snapshots["t01"] = replace(snap, mask=np.zeros_like(snap.mask))
    save_project(saved)
    assert not load_project(saved.folder).snapshots["t01"].mask.any()


def test_parameters_missing_keys_take_defaults_unknown_keys_fail(saved):
    path = saved.folder / "project.json"
    document = json.loads(path.read_text())
    document["parameters"] = {"points": 60}
    path.write_text(json.dumps(document))
    assert load_project(saved.folder).parameters == Parameters(points=60)
    document["parameters"] = {"points": 60, "lambda3": 1.0}
    path.write_text(json.dumps(document))
    with pytest.raises(ProjectFormatError, match=r"project\.json, field parameters.*lambda3"):
        load_project(saved.folder)


def test_version_1_is_migrated(saved):
    """A v1 document (the 0.0 prototype format) loads; its unfingerprinted results are dropped."""
    path = saved.folder / "project.json"
    v2 = json.loads(path.read_text())
    v1 = {
        "version": 1,
        "params": {"points": 70, "fps": 8.0},
        "views": v2["views"],
        "snapshots": [
            {
                "id": s["id"],
                "view_id": s["view"],
                "mask": s["mask"],
                "box": dict(zip("xywh", s["bbox"], strict=True)),
                "flip": s["flipped"],
                "hidden": s["excluded"],
            }
            for s in v2["snapshots"]
        ],
        "distances": {"side": [[0, 1], [1, 0]]},
    }
    path.write_text(json.dumps(v1))
    loaded = load_project(saved.folder)
    assert loaded.parameters == Parameters(points=70, fps=8.0)
    assert [(s.id, s.bbox, s.flipped, s.excluded) for s in loaded.snapshots.values()] == [
        (s.id, s.bbox, s.flipped, s.excluded) for s in saved.snapshots.values()
    ]
    assert not loaded.distances and not loaded.cycles and not loaded.fits
    assert json.loads(path.read_text())["version"] == 1  # loading never writes
    save_project(loaded)
    assert json.loads(path.read_text())["schema_version"] == 2


def test_save_refuses_a_project_that_would_not_load_and_writes_nothing(saved, tmp_path):
    before = tree_digest(saved.folder)
    bad = Snapshot("bad/id", "side", np.ones((2, 2), bool), (0, 0, 2, 2))
    saved.snapshots["bad/id"] = bad
    with pytest.raises(ProjectFormatError, match="nothing was saved.*not a valid id"):
        save_project(saved)
    del saved.snapshots["bad/id"]
    saved.snapshots["s09"] = Snapshot("s09", "side", np.ones((2, 2), bool), (199, 0, 2, 2))
    with pytest.raises(ProjectFormatError, match="outside the 200x120 photo"):
        save_project(saved)
    del saved.snapshots["s09"]
    saved.distances["side"] = Distances(("s01", "s02"), np.zeros((3, 3)), "x")
    with pytest.raises(ProjectFileError, match="shape"):
        save_project(saved)
    saved.parameters = Parameters(points=-1)
    with pytest.raises(ProjectFormatError, match="parameters.points"):
        save_project(saved)
    assert tree_digest(saved.folder) == before


def test_snapshot_of_a_missing_view_is_refused_on_save(saved):
    saved.snapshots["s05"] = Snapshot("s05", "front", np.ones((2, 2), bool), (0, 0, 2, 2))
    with pytest.raises(ProjectReferenceError, match="view 'front'"):
        save_project(saved)


def test_never_saved_project_needs_a_folder(photos):
    with pytest.raises(ProjectFileError, match="choose a folder"):
        save_project(new_project(photos))


def test_new_project_views(photos):
    project = new_project(photos)
    assert [(v.id, v.axis, v.template) for v in project.views.values()] == [
        ("side", "side", "quadruped"),
        ("top", "top", "quadruped"),
    ]
    assert all(Path(v.image).is_absolute() for v in project.views.values())
    assert project.folder is None and not project.snapshots
    three = new_project([photos[0]] * 3, axes=["side", "side", "1,0,0"], templates="bird")
    assert [(v.id, v.axis) for v in three.views.values()] == [
        ("side", "side"),
        ("view01", "side"),
        ("view02", (1.0, 0.0, 0.0)),
    ]
    assert {v.template for v in three.views.values()} == {"bird"}


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"axes": ["sideways", "top"]}, ProjectFormatError, "unknown axis 'sideways'"),
        ({"axes": ["side"]}, ProjectFormatError, "1 axes given for 2 photo"),
        ({"axes": ["0,0,0", "top"]}, ProjectFormatError, "non-zero"),
        ({"templates": ["a", "b", "c"]}, ProjectFormatError, "3 templates"),
    ],
)
def test_new_project_errors(photos, kwargs, error, message):
    with pytest.raises(error, match=message):
        new_project(photos, **kwargs)


def test_new_project_with_a_bad_photo(tmp_path, photos):
    fake = tmp_path / "fake.jpg"
    fake.write_text("no")
    with pytest.raises(ImageError, match="fake.jpg"):
        new_project([photos[0], fake])
    with pytest.raises(ProjectError, match="at least one photo"):
        new_project([])


def test_project_json_holds_every_field_of_the_project(saved):
    document = json.loads((saved.folder / "project.json").read_text())
    results = set(document["results"])
    assert results == set(RESULT_FIELDS)
    assert set(TABLE_FIELDS) | set(VALUE_FIELDS) <= set(document) | results


def test_cut_rect_is_saved_when_known_and_old_files_without_it_load(saved):
    """``cut_rect`` is an optional snapshot field of version 2 (as ``name`` and the link's
    later fields are): written only when known, absent in files saved before it existed."""
    path = saved.folder / "project.json"
    document = json.loads(path.read_text())
    rects = {s["id"]: s.get("cut_rect") for s in document["snapshots"] if "cut_rect" in s}
    assert rects == {"s01": [2, 1, 36, 30], "s03": [8, 5, 38, 32]}
    assert "cut_rect" not in document["snapshots"][1]  # None: not written
    assert document["schema_version"] == 2
    for entry in document["snapshots"]:  # as an older herdstudio wrote it
        entry.pop("cut_rect", None)
    path.write_text(json.dumps(document))
    loaded = load_project(saved.folder)
    assert all(s.cut_rect is None for s in loaded.snapshots.values())
    assert [s.bbox for s in loaded.snapshots.values()] == [s.bbox for s in saved.snapshots.values()]
    document["schema_version"] = 3  # a newer herdstudio's file is still refused, clearly
    path.write_text(json.dumps(document))
    with pytest.raises(ProjectError, match="version 3 was written by a newer herdstudio"):
        load_project(saved.folder)


def test_a_snapshot_refuses_a_rect_that_is_not_a_box():
    mask = np.ones((2, 3), bool)
    assert Snapshot("s", "v", mask, (1, 1, 3, 2), cut_rect=(0.0, 0, 5, 4)).cut_rect == (0, 0, 5, 4)
    with pytest.raises(ValueError, match="cut_rect"):
        Snapshot("s", "v", mask, (1, 1, 3, 2), cut_rect=(0, 0, 0, 4))

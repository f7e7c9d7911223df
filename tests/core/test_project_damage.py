"""Every kind of damage gives a typed ProjectError naming file and field, and changes nothing."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from factories.project_samples import sample_project, tree_digest, write_photos
from PIL import Image

from herdstudio.core.errors import (
    ProjectError,
    ProjectFileError,
    ProjectFormatError,
    ProjectReferenceError,
    ProjectVersionError,
)
from herdstudio.core.project.disk.io import load_project, save_project


@pytest.fixture(scope="module")
def pristine(tmp_path_factory) -> Path:
    """One saved sample project, copied for each test (saving it each time is slower)."""
    root = tmp_path_factory.mktemp("pristine")
    return save_project(sample_project(write_photos(root / "photos")), root / "p.herd")


@pytest.fixture
def folder(pristine, tmp_path) -> Path:
    return Path(shutil.copytree(pristine, tmp_path / "p.herd"))


def edit(change):
    """A damage that edits the parsed project.json with ``change(document)``."""

    def damage(folder: Path) -> None:
        path = folder / "project.json"
        document = json.loads(path.read_text())
        change(document)
        path.write_text(json.dumps(document, indent=2))

    return damage


def raw(change):
    """A damage that edits project.json as text."""

    def damage(folder: Path) -> None:
        path = folder / "project.json"
        path.write_bytes(change(path.read_bytes()))

    return damage


def first_mask(folder: Path) -> Path:
    return folder / json.loads((folder / "project.json").read_text())["snapshots"][0]["mask"]


def matrix_file(folder: Path) -> Path:
    document = json.loads((folder / "project.json").read_text())
    return folder / document["results"]["distances"]["side"]["matrix"]


def setitem(path, value):
    """edit() helper: set document[path...] = value."""

    def change(document):
        target = document
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value

    return edit(change)


def snapshot_field(field, value, index=0):
    return setitem(["snapshots", index, field], value)


def _duplicate_snapshot(document):
    document["snapshots"].append(dict(document["snapshots"][0]))


def _duplicate_view(document):
    document["views"].append(dict(document["views"][0]))


def _write_pickled_matrix(folder):
    np.save(matrix_file(folder), np.array([{"a": 1}], dtype=object), allow_pickle=True)


def _write_wrong_shape_matrix(folder):
    np.save(matrix_file(folder), np.zeros((2, 3)))


def _truncate_matrix(folder):
    path = matrix_file(folder)
    path.write_bytes(path.read_bytes()[:90])


def _resize_mask(folder):
    Image.fromarray(np.full((5, 5), 255, np.uint8)).save(first_mask(folder))


def _text_mask(folder):
    first_mask(folder).write_text("not a png")


def _symlink_outside(folder):
    outside = folder.parent / "outside.png"
    mask = first_mask(folder)
    outside.write_bytes(mask.read_bytes())
    mask.unlink()
    os.symlink(outside, mask)


def _missing_photo(folder):
    (folder / "images" / "top.png").unlink()


DAMAGES = {
    "truncated json": (raw(lambda b: b[: len(b) // 2]), ProjectFormatError, "not valid JSON"),
    "empty json": (raw(lambda b: b""), ProjectFormatError, "not valid JSON"),
    "not utf-8": (raw(lambda b: b"\xff\xfe" + b), ProjectFormatError, "not UTF-8"),
    "json list": (raw(lambda b: b"[1, 2]"), ProjectFormatError, "must hold a JSON object"),
    "duplicate json key": (
        raw(
            lambda b: b.replace(b'"schema_version": 2', b'"schema_version": 2, "schema_version": 2')
        ),
        ProjectFormatError,
        "duplicate key 'schema_version'",
    ),
    "NaN literal": (
        raw(lambda b: b.replace(b'"iou": 0.87', b'"iou": NaN')),
        ProjectFormatError,
        "NaN is not allowed",
    ),
    "future version": (
        setitem(["schema_version"], 99),
        ProjectVersionError,
        r"field schema_version: version 99 was written by a newer herdstudio; "
        r"this herdstudio reads versions 1 to 2",
    ),
    "unknown old version": (
        setitem(["schema_version"], 0),
        ProjectVersionError,
        "unknown version 0",
    ),
    "version as text": (
        setitem(["schema_version"], "2"),
        ProjectFormatError,
        "schema_version: must be an integer",
    ),
    "no version": (
        edit(lambda d: d.pop("schema_version")),
        ProjectVersionError,
        "no schema_version",
    ),
    "views not a list": (setitem(["views"], {}), ProjectFormatError, "field views: must be a list"),
    "bbox as text": (
        snapshot_field("bbox", "0,0,3,3"),
        ProjectFormatError,
        r"snapshots\[0\]\.bbox: must be a list",
    ),
    "bbox with 3 numbers": (
        snapshot_field("bbox", [0, 0, 3]),
        ProjectFormatError,
        "must have 4 items",
    ),
    "bbox float": (
        snapshot_field("bbox", [0.5, 0, 30, 24]),
        ProjectFormatError,
        "must be an integer",
    ),
    "negative bbox": (snapshot_field("bbox", [-1, 0, 30, 24]), ProjectFormatError, "out of range"),
    "bbox outside photo": (
        snapshot_field("bbox", [180, 4, 30, 24]),
        ProjectFormatError,
        "outside the 200x120 photo",
    ),
    "cut_rect outside photo": (
        snapshot_field("cut_rect", [170, 0, 40, 30]),
        ProjectFormatError,
        r"snapshots\[0\]\.cut_rect: \[170, 0, 40, 30\] reaches outside the 200x120 photo",
    ),
    "cut_rect with 3 numbers": (
        snapshot_field("cut_rect", [0, 0, 3]),
        ProjectFormatError,
        r"snapshots\[0\]\.cut_rect: must have 4 items",
    ),
    "empty cut_rect": (
        snapshot_field("cut_rect", [0, 0, 0, 10]),
        ProjectFormatError,
        r"snapshots\[0\]\.cut_rect: 0 is out of range",
    ),
    "flipped as text": (
        snapshot_field("flipped", "yes"),
        ProjectFormatError,
        r"snapshots\[0\]\.flipped: must be true or false",
    ),
    "unknown snapshot key": (
        snapshot_field("colour", "red"),
        ProjectFormatError,
        r"snapshots\[0\]: unknown key\(s\) colour",
    ),
    "missing snapshot key": (
        edit(lambda d: d["snapshots"][1].pop("mask")),
        ProjectFormatError,
        r"snapshots\[1\]\.mask: is missing",
    ),
    "points as text": (
        setitem(["parameters", "points"], "100"),
        ProjectFormatError,
        "parameters.points: must be an integer",
    ),
    "negative fps": (
        setitem(["parameters", "fps"], -5),
        ProjectFormatError,
        "parameters.fps: -5.0 is out of range",
    ),
    "bad cycle choice": (
        setitem(["parameters", "cycle"], "triple"),
        ProjectFormatError,
        "parameters.cycle",
    ),
    "bad axis": (
        setitem(["views", 0, "axis"], "diagonal"),
        ProjectFormatError,
        r"views\[0\]\.axis: unknown axis",
    ),
    "zero axis": (
        setitem(["views", 1, "axis"], [0, 0, 0]),
        ProjectFormatError,
        r"views\[1\]\.axis",
    ),
    "id with a slash": (snapshot_field("id", "../s01"), ProjectFormatError, "not a valid id"),
    "iou above 1": (
        setitem(["results", "fits", "s01", "iou"], 1.5),
        ProjectFormatError,
        "results.fits.s01.iou",
    ),
    "bad cycle kind": (
        setitem(["results", "cycles", "side", "kind"], "round"),
        ProjectFormatError,
        "must be half or full",
    ),
    "bad quaternion": (
        setitem(["results", "fits", "s01", "pose", "root"], [0, 0, 0, 0]),
        ProjectFormatError,
        "not a valid rotation",
    ),
    "duplicate snapshot ids": (
        edit(_duplicate_snapshot),
        ProjectReferenceError,
        r"snapshots\[6\]\.id: 's01' is already a snapshot id",
    ),
    "duplicate view ids": (
        edit(_duplicate_view),
        ProjectReferenceError,
        r"views\[2\]\.id: duplicate view id 'side'",
    ),
    "snapshot id equals a view id": (
        snapshot_field("id", "side", index=5),
        ProjectReferenceError,
        "is already a view id",
    ),
    "unknown view": (
        snapshot_field("view", "front"),
        ProjectReferenceError,
        r"snapshots\[0\]\.view: refers to view 'front'",
    ),
    "distances unknown snapshot": (
        setitem(["results", "distances", "side", "snapshot_ids", 0], "s99"),
        ProjectReferenceError,
        r"results\.distances\.side\.snapshot_ids\[0\]: refers to snapshot 's99'",
    ),
    "duplicate id in distances": (
        setitem(["results", "distances", "side", "snapshot_ids", 1], "s01"),
        ProjectReferenceError,
        "duplicate id 's01'",
    ),
    "cycle of another view": (
        setitem(["results", "cycles", "side", "order", 0], "t01"),
        ProjectReferenceError,
        "not in view 'side'",
    ),
    "fit of unknown snapshot": (
        edit(lambda d: d["results"]["fits"].update(s77=d["results"]["fits"]["s01"])),
        ProjectReferenceError,
        "results.fits.s77: refers to snapshot 's77'",
    ),
    "link to unknown view": (
        setitem(["results", "link", "views", 1], "back"),
        ProjectReferenceError,
        "view 'back'",
    ),
    "constraint unknown snapshot": (
        setitem(["constraints", "side", "pinned", 0], "zz"),
        ProjectReferenceError,
        "constraints.side.pinned",
    ),
    "missing mask file": (
        lambda f: first_mask(f).unlink(),
        ProjectFileError,
        r"snapshots\[0\]\.mask: 'masks/s01-\w+\.png' does not exist",
    ),
    "mask path with ..": (
        snapshot_field("mask", "../outside.png"),
        ProjectFileError,
        r"snapshots\[0\]\.mask: '\.\./outside\.png' leads outside",
    ),
    "mask path hidden ..": (
        snapshot_field("mask", "masks/../../x.png"),
        ProjectFileError,
        "leads outside",
    ),
    "absolute mask path": (
        snapshot_field("mask", "/etc/passwd"),
        ProjectFileError,
        "is an absolute path",
    ),
    "windows mask path": (
        snapshot_field("mask", "C:/masks/a.png"),
        ProjectFileError,
        "is an absolute path",
    ),
    "backslash mask path": (
        snapshot_field("mask", "masks\\a.png"),
        ProjectFileError,
        "not a valid relative path",
    ),
    "symlink escaping": (
        _symlink_outside,
        ProjectFileError,
        "link to a file outside the project folder",
    ),
    "absolute photo path": (
        setitem(["views", 0, "image"], "/tmp/x.jpg"),
        ProjectFileError,
        r"views\[0\]\.image: '/tmp/x\.jpg' is an absolute path",
    ),
    "missing photo": (
        _missing_photo,
        ProjectFileError,
        r"views\[1\]\.image: 'images/top\.png' does not exist",
    ),
    "photo of a view without snapshots missing": (
        edit(lambda d: d["views"].append({"id": "front", "image": "images/none.jpg"})),
        ProjectFileError,
        r"views\[2\]\.image: 'images/none\.jpg' does not exist",
    ),
    "mask of the wrong size": (
        _resize_mask,
        ProjectFileError,
        "is 5x5 pixels but the snapshot's bbox is 30x24",
    ),
    "mask not an image": (_text_mask, ProjectFileError, r"snapshots\[0\]\.mask: .*not an image"),
    "pickled matrix": (
        _write_pickled_matrix,
        ProjectFileError,
        "results.distances.side.matrix: .*not a readable .npy",
    ),
    "matrix of the wrong shape": (
        _write_wrong_shape_matrix,
        ProjectFileError,
        r"shape \(2, 3\), expected \(4, 4\)",
    ),
    "truncated matrix": (_truncate_matrix, ProjectFileError, "not a readable .npy"),
    "missing project.json": (
        lambda f: (f / "project.json").unlink(),
        ProjectFileError,
        "project.json is missing",
    ),
}


@pytest.mark.parametrize("name", list(DAMAGES))
def test_damage_raises_a_typed_error_and_changes_nothing(folder, name):
    damage, error, message = DAMAGES[name]
    damage(folder)
    before = tree_digest(folder.parent)
    with pytest.raises(error, match=message) as caught:
        load_project(folder)
    assert str(folder) in str(caught.value)  # the message names the file
    assert tree_digest(folder.parent) == before


def test_errors_carry_file_and_field(folder):
    snapshot_field("flipped", 1)(folder)
    with pytest.raises(ProjectFormatError) as caught:
        load_project(folder)
    assert caught.value.file == str(folder / "project.json")
    assert caught.value.field == "snapshots[0].flipped"


def test_missing_folder(tmp_path):
    with pytest.raises(ProjectFileError, match="no such project folder"):
        load_project(tmp_path / "nothing.herd")


def test_damage_errors_are_project_errors():
    assert all(issubclass(error, ProjectError) for _, error, _ in DAMAGES.values())

"""Atomic writes: the target is either the old or the new file, never a mix or a leftover."""

from __future__ import annotations

import json
import math
import os

import cv2
import numpy as np
import pytest

from herdstudio.core.errors import HerdstudioError
from herdstudio.core.project.disk import atomic
from herdstudio.core.project.disk.atomic import (
    TEMP_PREFIX,
    atomic_copy_file,
    atomic_save_npy,
    atomic_save_png,
    atomic_write_bytes,
    atomic_write_json,
    atomic_write_text,
    dumps_json,
)


def leftovers(folder):
    return [p.name for p in folder.iterdir() if p.name.startswith(TEMP_PREFIX)]


def test_write_bytes_and_text_replace_the_file(tmp_path):
    target = tmp_path / "a.bin"
    atomic_write_bytes(target, b"old")
    atomic_write_bytes(target, b"new")
    assert target.read_bytes() == b"new"
    atomic_write_text(tmp_path / "t.txt", "h\u00e9\nline\n")
    assert (tmp_path / "t.txt").read_bytes() == "h\u00e9\nline\n".encode()
    assert leftovers(tmp_path) == []


def test_json_is_sorted_indented_and_ends_with_a_newline(tmp_path):
    target = tmp_path / "doc.json"
    atomic_write_json(target, {"b": 1, "a": {"d": [1, 2], "c": None}})
    text = target.read_text()
    assert text == '{\n  "a": {\n    "c": null,\n    "d": [1, 2]\n  },\n  "b": 1\n}\n'


def test_dumps_json_reads_back_like_json(rng):
    doc = {
        "ids": [f"s{i:02d}" for i in range(40)],
        "bbox": [1, 2, 3, 4],
        "nested": [[1.5, 2.5], {"z": True, "a": []}, {}],
        3: "int key",
        "text": 'quote " and \u00e9',
        "numbers": rng.normal(size=5).tolist(),
    }
    text = dumps_json(doc)
    assert json.loads(text) == json.loads(json.dumps(doc))
    assert '"bbox": [1, 2, 3, 4]' in text  # short scalar lists stay on one line
    assert max(len(line) for line in text.splitlines()) <= 100


def test_nan_or_unserialisable_values_leave_the_old_file(tmp_path):
    target = tmp_path / "doc.json"
    atomic_write_json(target, {"ok": 1})
    before = target.read_bytes()
    with pytest.raises(ValueError):
        atomic_write_json(target, {"bad": math.nan})
    with pytest.raises(TypeError):
        atomic_write_json(target, {"bad": object()})
    assert target.read_bytes() == before
    assert leftovers(tmp_path) == []


def test_failure_during_replace_removes_the_temp_file(tmp_path, monkeypatch):
    target = tmp_path / "a.bin"
    atomic_write_bytes(target, b"old")

    def broken_replace(src, dst):
        raise OSError("disk on fire")

    monkeypatch.setattr(atomic.os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk on fire"):
        atomic_write_bytes(target, b"new")
    assert target.read_bytes() == b"old"
    assert leftovers(tmp_path) == []


def test_missing_folder_raises_and_writes_nothing(tmp_path):
    with pytest.raises(FileNotFoundError):
        atomic_write_bytes(tmp_path / "nope" / "a.bin", b"x")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("channels", [None, 3, 4])
def test_png_round_trip_keeps_rgb_order(tmp_path, rng, channels):
    shape = (7, 9) if channels is None else (7, 9, channels)
    image = rng.integers(0, 256, shape, dtype=np.uint8)
    target = tmp_path / "img.png"
    atomic_save_png(target, image)
    back = cv2.imread(str(target), cv2.IMREAD_UNCHANGED)
    if channels == 3:
        back = cv2.cvtColor(back, cv2.COLOR_BGR2RGB)
    elif channels == 4:
        back = cv2.cvtColor(back, cv2.COLOR_BGRA2RGBA)
    np.testing.assert_array_equal(back, image)


def test_png_of_a_bool_array_is_0_and_255(tmp_path):
    mask = np.zeros((4, 5), bool)
    mask[1:3, 2:4] = True
    atomic_save_png(tmp_path / "m.png", mask)
    back = cv2.imread(str(tmp_path / "m.png"), cv2.IMREAD_UNCHANGED)
    assert back.dtype == np.uint8 and back.ndim == 2
    assert set(np.unique(back)) == {0, 255}


@pytest.mark.parametrize(
    "array",
    [np.zeros((3, 3), np.float32), np.zeros((3, 3, 2), np.uint8), np.zeros((0, 3), np.uint8)],
)
def test_png_refuses_arrays_it_cannot_encode(tmp_path, array):
    with pytest.raises(HerdstudioError):
        atomic_save_png(tmp_path / "x.png", array)
    assert list(tmp_path.iterdir()) == []


def test_npy_round_trip_without_pickle(tmp_path, rng):
    matrix = rng.normal(size=(5, 5))
    atomic_save_npy(tmp_path / "d.npy", matrix)
    np.testing.assert_array_equal(np.load(tmp_path / "d.npy", allow_pickle=False), matrix)
    with pytest.raises(HerdstudioError, match="pickle"):
        atomic_save_npy(tmp_path / "o.npy", np.array([{}], dtype=object))


def test_copy_file(tmp_path):
    source = tmp_path / "src.bin"
    source.write_bytes(os.urandom(3 << 20))
    (tmp_path / "out").mkdir()
    atomic_copy_file(source, tmp_path / "out" / "dst.bin")
    assert (tmp_path / "out" / "dst.bin").read_bytes() == source.read_bytes()
    assert leftovers(tmp_path / "out") == []


def test_written_files_get_the_usual_mode_not_private(tmp_path):
    import os

    from herdstudio.core.project.disk.atomic import atomic_write_text

    target = tmp_path / "a.txt"
    atomic_write_text(target, "x")
    umask = os.umask(0o022)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask
    target.chmod(0o640)
    atomic_write_text(target, "y")
    assert target.stat().st_mode & 0o777 == 0o640

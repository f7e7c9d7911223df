"""``left_out.photo_size`` reads a photo's header once per path and modification time."""

import os

import numpy as np
from PIL import Image

from herdstudio.core.order import left_out
from herdstudio.core.project.model import Project, View


def test_photo_size_opens_the_file_once_until_it_changes(tmp_path, monkeypatch):
    (tmp_path / "images").mkdir()
    path = tmp_path / "images" / "side.png"
    Image.fromarray(np.zeros((30, 40, 3), np.uint8)).save(path)
    project = Project(folder=tmp_path)
    project.views["side"] = View(id="side", image="images/side.png", axis="side")
    opened: list[str] = []
    real = left_out._header_size
    monkeypatch.setattr(left_out, "_header_size", lambda p: opened.append(p) or real(p))
    assert left_out.photo_size(project, "side") == (40, 30)
    assert left_out.photo_size(project, "side") == (40, 30)
    assert len(opened) == 1
    Image.fromarray(np.zeros((20, 50, 3), np.uint8)).save(path)
    stat = path.stat()
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1_000_000_000))
    assert left_out.photo_size(project, "side") == (50, 20)
    assert len(opened) == 2
    path.unlink()
    assert left_out.photo_size(project, "side") is None

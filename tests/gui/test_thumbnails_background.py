"""A view's full photo read off the GUI thread, and thumbnails kept across equal copies."""

import dataclasses

from factories.synthetic_projects import ellipse_project
from PIL import Image

from herdstudio.gui.panels import thumbnails
from herdstudio.gui.workers import JobRunner


def test_a_views_photo_is_read_in_the_background_once(qtbot, tmp_path):
    project = ellipse_project(tmp_path / "proj", 4)
    runner = JobRunner()
    assert not thumbnails.load_photo_in_background(runner, project, "side")  # not the window's
    with qtbot.waitSignal(runner.finished, timeout=30000):
        thumbnails.load_in_background(runner, project)  # as the window does when it opens one
    assert thumbnails.cached_photo(project, "side") is None
    with qtbot.waitSignal(runner.finished, timeout=30000):
        assert thumbnails.load_photo_in_background(runner, project, "side")
        assert thumbnails.photo_expected(project, "side")  # nobody else reads it meanwhile
    photo = thumbnails.cached_photo(project, "side")
    with Image.open(project.image_path("side")) as image:
        assert photo is not None and photo.shape[:2] == image.size[::-1]
    assert not thumbnails.load_photo_in_background(runner, project, "side")  # known now
    assert not runner.is_running()


def test_an_equal_copy_of_a_snapshot_keeps_its_thumbnail(qtbot, tmp_path):
    project = ellipse_project(tmp_path / "proj", 4)
    thumbs = thumbnails.Thumbnails(48)
    sid = next(iter(project.snapshots))
    first = thumbs.get(project, sid)
    project.snapshots[sid] = dataclasses.replace(project.snapshots[sid])  # as the heading step
    assert thumbs.get(project, sid).cacheKey() == first.cacheKey()
    project.snapshots[sid] = dataclasses.replace(project.snapshots[sid], flipped=True)
    assert thumbs.get(project, sid).cacheKey() != first.cacheKey()

"""Issue 22 (8): the playback sprites are kept, so opening a project does not rebuild them."""

import numpy as np
from factories.synthetic_projects import two_view_project

from herdstudio.core.project.disk import io as project_io
from herdstudio.gui import sprite_cache
from herdstudio.gui.panels.playback_panel import PlaybackPanel
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner


def _panel(qtbot, folder):
    session = Session()
    runner = JobRunner()
    panel = PlaybackPanel(session, runner)
    qtbot.addWidget(panel)
    panel.resize(900, 600)
    panel.show()
    session.set_project(project_io.load_project(folder))
    qtbot.waitUntil(lambda: panel.playback is not None, timeout=30000)
    runner.wait(30000)
    return panel


def test_a_reopened_project_plays_from_the_kept_sprites(qtbot, tmp_path, monkeypatch):
    monkeypatch.setenv(sprite_cache.CACHE_ENV, str(tmp_path / "cache"))
    folder = tmp_path / "proj"
    project_io.save_project(two_view_project(folder, 6, 4), folder)
    before = sorted(p.relative_to(folder) for p in folder.rglob("*"))
    first = _panel(qtbot, folder)
    assert len(list((tmp_path / "cache" / "sprites").glob("*.npz"))) == 2  # one per view
    assert sorted(p.relative_to(folder) for p in folder.rglob("*")) == before  # untouched

    def no_build(*args, **kwargs):
        raise AssertionError("sprites rebuilt although they were kept")

    monkeypatch.setattr(sprite_cache, "build_sprites", no_build)
    second = _panel(qtbot, folder)
    for view in ("side", "top"):
        a, b = first.sets[view], second.sets[view]
        assert a.inputs == b.inputs and a.snapshot_ids == b.snapshot_ids
        assert all(
            np.array_equal(x.rgba, y.rgba) for x, y in zip(a.sprites, b.sprites, strict=True)
        )
        assert a.anchor_xy == b.anchor_xy


def test_stale_or_broken_kept_sprites_are_rebuilt(qtbot, tmp_path, monkeypatch):
    monkeypatch.setenv(sprite_cache.CACHE_ENV, str(tmp_path / "cache"))
    folder = tmp_path / "proj"
    project_io.save_project(two_view_project(folder, 6, 4), folder)
    first = _panel(qtbot, folder)
    cache = sprite_cache.SpriteCache()
    assert cache.load("side", "another fingerprint") is None  # only its own inputs
    cache.path(first.sets["top"].inputs).write_bytes(b"PK broken")
    again = _panel(qtbot, folder)
    assert again.sets["top"].sprites  # an unreadable file is built again

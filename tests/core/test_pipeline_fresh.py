"""The freshness questions asked of the pipeline by the stages' callers."""

from __future__ import annotations

import dataclasses

from factories.export_synth import synthetic_project

from herdstudio.core import pipeline
from herdstudio.core.animate.sprites import build_sprites
from herdstudio.core.order import ordering


def _changed_mask(project, sid):
    snap = project.snapshots[sid]
    mask = snap.mask.copy()
    mask[0, 0] = not mask[0, 0]
    project.snapshots[sid] = dataclasses.replace(snap, mask=mask)


def test_the_cycle_step_is_handed_the_distances_only_while_they_are_current(tmp_path, monkeypatch):
    project = synthetic_project(tmp_path, views=(("side", 5, "half"),))
    pipeline.commit(project, pipeline.ensure(project, ("distances",)))
    stored = project.distances["side"]
    handed = []
    compute = ordering.compute_cycle

    def spy(project, view_id, *, distances=None, progress=None):
        handed.append(distances)
        return compute(project, view_id, distances=distances, progress=progress)

    monkeypatch.setattr(ordering, "compute_cycle", spy)
    pipeline.ensure(project, ("cycle",), force=True)
    assert handed == [stored]
    _changed_mask(project, "side00")
    assert not pipeline.is_fresh(project, "distances", "side")
    pipeline.ensure(project, ("cycle",), force=True)
    assert handed[-1] is None  # stale: compute_cycle computes them itself


def test_sprites_are_current_until_what_they_were_built_from_changes(tmp_path):
    project = synthetic_project(tmp_path, views=(("side", 3, "half"),))
    sprites = build_sprites(project, "side", max_side=64)
    assert pipeline.sprites_current(project, sprites, max_side=64)
    assert not pipeline.sprites_current(project, sprites, max_side=128)
    _changed_mask(project, "side00")
    assert not pipeline.sprites_current(project, sprites, max_side=64)


def test_usable_distances_survive_an_exclusion_but_not_a_new_mask(tmp_path):
    project = synthetic_project(tmp_path, views=(("side", 5, "half"),))
    pipeline.commit(project, pipeline.ensure(project, ("distances",)))
    stored = project.distances["side"]
    snap = project.snapshots["side04"]
    project.snapshots["side04"] = dataclasses.replace(snap, excluded=True)
    assert not pipeline.is_fresh(project, "distances", "side")
    assert pipeline.usable_distances(project, "side") is stored
    _changed_mask(project, "side01")
    assert pipeline.usable_distances(project, "side") is None

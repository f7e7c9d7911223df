"""run_pipeline: what is missing or stale is computed, the rest reused, work saved.

The step functions are replaced by counting fakes here (the real ones are exercised on
the README's example in tests/test_cli_run.py), so these tests check the bookkeeping:
fingerprints, order, manual fits, the link rule, saving and cancelling.
"""

from __future__ import annotations

import dataclasses

import pytest
from factories.export_synth import synthetic_project

from herdstudio.core import pipeline
from herdstudio.core.errors import Cancelled, OrderingError, TemplateError
from herdstudio.core.order import ordering
from herdstudio.core.pose import heading, link_step, posing
from herdstudio.core.project.model import (
    Cycle,
    Distances,
    Fit,
    Heading,
    Link,
    fingerprint,
    mask_digest,
)


class FakeSteps:
    """Step functions whose inputs are mask digests; each compute is counted."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.calls: list[tuple[str, str]] = []
        for name in (
            "distances_inputs",
            "compute_distances",
            "cycle_inputs",
            "compute_cycle",
        ):
            monkeypatch.setattr(ordering, name, getattr(self, name))
        for name in ("fit_inputs", "compute_fit"):
            monkeypatch.setattr(posing, name, getattr(self, name))
        for name in ("link_inputs", "compute_link"):
            monkeypatch.setattr(link_step, name, getattr(self, name))
        for name in ("heading_inputs", "compute_heading"):
            monkeypatch.setattr(heading, name, getattr(self, name))
        self.fail_on: str | None = None

    def _call(self, what: str, key: str) -> None:
        self.calls.append((what, key))
        if self.fail_on == f"{what}:{key}":
            raise OrderingError(f"cannot {what} {key}")

    def heading_inputs(self, project, view):
        return fingerprint("heading", [mask_digest(s.mask) for s in project.snapshots_of(view)])

    def compute_heading(self, project, view, *, progress=None):
        self._call("heading", view)
        ids = [s.id for s in project.snapshots_of(view)]
        facing = dict.fromkeys(ids, "right")
        digests = {s.id: mask_digest(s.mask) for s in project.snapshots_of(view)}
        confidence = dict.fromkeys(ids, 1.0)
        inputs = self.heading_inputs(project, view)
        return Heading(view, "right", facing, confidence, digests, inputs)

    def distances_inputs(self, project, view):
        return fingerprint([mask_digest(s.mask) for s in project.snapshots_of(view)])

    def compute_distances(self, project, view, *, progress=None):
        self._call("distances", view)
        if progress:
            progress(1, 2)
        ids = tuple(s.id for s in project.snapshots_of(view))
        return Distances(ids, [[0.0] * len(ids)] * len(ids), self.distances_inputs(project, view))

    def cycle_inputs(self, project, view):
        return fingerprint(project.distances[view].inputs, "cycle")

    def compute_cycle(self, project, view, *, distances=None, progress=None):
        self._call("cycle", view)
        order = tuple(s.id for s in project.snapshots_of(view, include_excluded=False))
        kind = "half"
        return Cycle(
            view, order, kind, 1.0, {}, (), (order[0], order[-1]), self.cycle_inputs(project, view)
        )

    def fit_inputs(self, project, sid):
        return fingerprint(mask_digest(project.snapshots[sid].mask))

    def compute_fit(self, project, sid, *, progress=None):
        self._call("fit", sid)
        snap = project.snapshots[sid]
        x, y, w, h = snap.bbox
        placement = {"tx": x + w / 2, "ty": y + h / 2, "scale": 10.0, "flip": 0.0}
        return Fit(
            sid, "quadruped", {"root": (1, 0, 0, 0)}, placement, 0.8, self.fit_inputs(project, sid)
        )

    def link_inputs(self, project):
        return fingerprint([project.cycles[v].inputs for v in sorted(project.cycles)])

    def compute_link(self, project):
        self._call("link", "")
        a, b = list(project.cycles)
        return Link((a, b), 0, False, (0.0,), ((0, 0),), self.link_inputs(project))


@pytest.fixture
def fake(monkeypatch):
    return FakeSteps(monkeypatch)


@pytest.fixture
def project(tmp_path):
    project = synthetic_project(
        tmp_path / "photos", views=(("side", 4, "half"), ("top", 3, "full"))
    )
    project.distances.clear()
    project.cycles.clear()
    project.fits.clear()
    project.link = None
    return project


def test_first_run_computes_everything_second_reuses(project, fake, tmp_path, monkeypatch):
    saves = []
    monkeypatch.setattr(pipeline, "save_project", lambda p: saves.append(p) or tmp_path)
    project.folder = tmp_path / "p.herd"
    first = pipeline.run_pipeline(project)
    assert first.count("computed", "distances") == 2 and first.count("computed", "fit") == 7
    assert first.count("computed", "link") == 1 and set(first.sprites) == {"side", "top"}
    assert len(saves) == 1 and first.saved == tmp_path
    fake.calls.clear()
    second = pipeline.run_pipeline(project)
    assert fake.calls == []
    assert second.count("reused") == 2 + 2 + 2 + 7 + 1 and not second.changed
    assert len(saves) == 1 and second.saved is None  # nothing new: not saved again
    assert any("sprites" in line for line in second.summary())


def test_a_changed_mask_recomputes_only_what_depends_on_it(project, fake):
    pipeline.run_pipeline(project, save=False)
    fake.calls.clear()
    snap = project.snapshots["top01"]
    mask = snap.mask.copy()
    mask[0, 0] = not mask[0, 0]
    project.snapshots["top01"] = dataclasses.replace(snap, mask=mask)
    pipeline.run_pipeline(project, save=False)
    assert fake.calls == [
        ("heading", "top"),
        ("distances", "top"),
        ("cycle", "top"),
        ("fit", "top01"),
        ("link", ""),
    ]


def test_force_recomputes_and_manual_fits_are_kept(project, fake):
    pipeline.run_pipeline(project, save=False)
    project.fits["side02"] = dataclasses.replace(project.fits["side02"], manual=True, inputs="old")
    fake.calls.clear()
    report = pipeline.run_pipeline(project, save=False)
    kept = [r for r in report.records if r.action == "kept"]
    assert [r.key for r in kept] == ["side02"] and "hand-corrected" in kept[0].note
    assert fake.calls == []
    forced = pipeline.run_pipeline(project, save=False, force=True)
    assert forced.count("computed", "fit") == 7 and forced.count("kept") == 0


def test_one_view_has_no_link(project, fake):
    for sid in [s for s in project.snapshots if s.startswith("top")]:
        del project.snapshots[sid]
    del project.views["top"]
    report = pipeline.run_pipeline(project, save=False)
    assert [r.action for r in report.records if r.step == "link"] == ["skipped"]
    assert ("link", "") not in fake.calls and project.link is None


def test_progress_and_log_cover_the_run(project, fake):
    seen, lines = [], []
    pipeline.run_pipeline(
        project, save=False, progress=lambda d, t: seen.append((d, t)), log=lines.append
    )
    assert seen[-1][0] == seen[-1][1]
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    assert lines[0].startswith("[1/") and "heading side: computed" in lines[0]
    assert "distances side: computed" in lines[1]
    assert len(lines) == 2 + 2 + 2 + 7 + 1 + 2
    lines.clear()
    pipeline.run_pipeline(project, save=False, log=lines.append)
    assert [line.split("] ")[1].split(" in ")[0] for line in lines] == [
        "sprites side: computed",
        "sprites top: computed",
    ]


def test_finished_steps_are_saved_when_a_later_one_fails(project, fake, tmp_path, monkeypatch):
    saves = []
    monkeypatch.setattr(pipeline, "save_project", lambda p: saves.append(dict(p.distances)))
    project.folder = tmp_path
    fake.fail_on = "cycle:top"
    with pytest.raises(OrderingError, match="cannot cycle top"):
        pipeline.run_pipeline(project)
    assert len(saves) == 1 and set(saves[0]) == {"side", "top"}


def test_cancelling_stops_and_keeps_finished_work(project, fake, tmp_path, monkeypatch):
    saves = []
    monkeypatch.setattr(pipeline, "save_project", lambda p: saves.append(set(p.fits)))
    project.folder = tmp_path

    def cancel(done, total):
        if done >= 7 * pipeline.STEP_UNITS:  # headings, distances, cycles, a fit
            raise Cancelled("stop")

    with pytest.raises(Cancelled):
        pipeline.run_pipeline(project, progress=cancel)
    assert saves and len(saves[0]) >= 1


def test_stale_results_name_what_a_run_would_redo(project, fake):
    pipeline.run_pipeline(project, save=False)
    assert pipeline.stale_results(project) == []
    snap = project.snapshots["side01"]
    mask = snap.mask.copy()
    mask[0, 0] = not mask[0, 0]
    project.snapshots["side01"] = dataclasses.replace(snap, mask=mask)
    stale = pipeline.stale_results(project)
    assert "the shape distances of view 'side' are stale" in stale
    assert "the fit of snapshot 'side01' is stale" in stale


def states(project, *args, **kwargs):
    return {(s.step, s.key): s.state for s in pipeline.status(project, *args, **kwargs)}


def test_status_names_each_result_missing_stale_hand_kept_or_up_to_date(project, fake):
    before = states(project)
    assert before == {
        ("heading", "side"): "missing",
        ("heading", "top"): "missing",
        ("distances", "side"): "missing",
        ("distances", "top"): "missing",
        ("cycle", "side"): "missing",
        ("cycle", "top"): "missing",
    }  # no cycle yet: no fit or link is asked for
    pipeline.run_pipeline(project, save=False)
    after = states(project)
    assert len(after) == 2 + 2 + 2 + 7 + 1 and set(after.values()) == {"up to date"}
    project.fits["side02"] = dataclasses.replace(project.fits["side02"], manual=True, inputs="x")
    del project.fits["side03"]
    snap = project.snapshots["top01"]
    project.snapshots["top01"] = dataclasses.replace(snap, mask=~snap.mask)
    now = states(project)
    assert now["fit", "side02"] == "hand-kept" and now["fit", "side03"] == "missing"
    assert now["distances", "top"] == now["fit", "top01"] == "stale"
    assert now["distances", "side"] == "up to date"
    assert states(project, ["fit"], keys=["side02"]) == {("fit", "side02"): "hand-kept"}
    assert set(states(project, ["distances", "cycle"], views=["side"])) == {
        ("distances", "side"),
        ("cycle", "side"),
    }


def test_ensure_computes_only_the_steps_asked_for(project, fake):
    report = pipeline.ensure(project, ("distances", "cycle"), views=["top"])
    assert fake.calls == [("distances", "top"), ("cycle", "top")]
    assert not report.sprites and report.saved is None
    pipeline.commit(project, report)
    assert set(project.cycles) == {"top"}
    fake.calls.clear()
    pipeline.commit(project, pipeline.ensure(project, ("distances", "cycle", "fit")))
    assert fake.calls == [("distances", "side"), ("cycle", "side")] + [
        ("fit", sid) for sid in (*project.cycles["side"].order, *project.cycles["top"].order)
    ]
    fake.calls.clear()
    report = pipeline.ensure(project, ("fit", "link"))
    assert fake.calls == [("link", "")] and report.count("reused", "fit") == 7


def test_ensure_changes_nothing_and_returns_one_edit(project, fake):
    before = {name: dict(getattr(project, name)) for name in ("snapshots", "distances", "fits")}
    report = pipeline.ensure(project)
    assert project.cycles == {} and project.headings == {} and project.link is None
    assert {name: dict(getattr(project, name)) for name in before} == before
    edit = report.edit
    assert edit.text == "Compute 2 headings, 2 distances, 2 cycles, 7 fits, the link"
    edit.apply(project)
    assert set(project.cycles) == {"side", "top"} and project.link is not None
    assert pipeline.stale_results(project) == [] and pipeline.is_current(project, "link")
    edit.revert(project)
    assert project.cycles == {} and project.link is None
    fake.calls.clear()
    again = pipeline.ensure(project, ("distances",), views=["side"])
    assert again.edit is not None and [c[:2] for c in again.edit.changes] == [("distances", "side")]


def test_ensure_keeps_the_finished_work_of_a_failed_run_in_its_report(project, fake):
    fake.fail_on = "cycle:top"
    report = pipeline.PipelineReport()
    with pytest.raises(OrderingError):
        pipeline.ensure(project, report=report)
    assert project.distances == {}  # untouched
    assert {c[:2] for c in report.edit.changes} >= {("distances", "side"), ("cycles", "side")}


def test_ensure_forces_one_step_and_replaces_hand_kept_fits_on_request(project, fake):
    pipeline.run_pipeline(project, save=False)
    project.fits["side02"] = dataclasses.replace(project.fits["side02"], manual=True)
    fake.calls.clear()
    report = pipeline.ensure(project, ("distances", "cycle"), views=["side"], force={"cycle"})
    assert fake.calls == [("cycle", "side")] and report.edit is not None
    fake.calls.clear()
    kept = pipeline.ensure(project, ("fit",), keys=["side02", "side03"])
    assert fake.calls == [] and kept.edit is None and kept.count("kept") == 1
    replaced = pipeline.ensure(project, ("fit",), keys=["side02", "side03"], hand_kept=True)
    assert fake.calls == [("fit", "side02")] and replaced.edit.text == "Compute 1 fit"


def test_a_fingerprint_that_cannot_be_computed_is_stale_with_the_reason(project, fake, monkeypatch):
    pipeline.run_pipeline(project, save=False)

    def broken(project, sid):
        raise TemplateError("template file 'legs.json' is missing")

    monkeypatch.setattr(posing, "fit_inputs", broken)
    entry = pipeline.status(project, ["fit"], keys=["side01"])[0]
    assert entry.state == "stale" and "legs.json" in entry.note


def test_info_agrees_with_run_on_hand_corrected_fits(project, fake, tmp_path):
    from herdstudio.commands.project import summarize

    pipeline.run_pipeline(project, save=False)
    project.folder = tmp_path
    project.fits["side02"] = dataclasses.replace(project.fits["side02"], manual=True, inputs="x")
    lines = summarize(project)
    assert any("fits: 7 of 7 snapshots (1 hand-kept, 6 up to date)" in line for line in lines)
    assert any(line.startswith("  link side+top") and "up to date" in line for line in lines)
    report = pipeline.run_pipeline(project, save=False)
    assert report.count("kept", "fit") == 1 and report.count("computed", "fit") == 0

"""Per-frame holds (issue 22): the playback's cumulative timeline, the saved field, the exports."""

from __future__ import annotations

import json

import pytest
from export_checks import frame_delays
from factories.export_synth import synthetic_project
from factories.project_samples import sample_project, write_photos

from herdstudio.cli import main
from herdstudio.core.animate.inbetweens import dense_holds
from herdstudio.core.animate.playback import Playback, Sync, Track
from herdstudio.core.errors import ExportError, ProjectFormatError, ProjectReferenceError
from herdstudio.core.export.folder import export_project
from herdstudio.core.project.disk.io import load_project, save_project

HELD = Track("v", ("a", "b", "c"), "full", (1.0, 2.0, 1.0))


def shown(pb: Playback, view: str, times: list[float]) -> list[str]:
    return [pb.frame_at(t).views[view].snapshot_id for t in times]


def middles(pb: Playback, count: int) -> list[float]:
    step = 1.0 / (pb.fps * pb.speed)
    return [(k + 0.5) * step for k in range(count)]


def test_a_held_frame_stays_its_steps_and_lengthens_the_period():
    pb = Playback([HELD], fps=10)
    assert pb.period == pytest.approx(0.4)
    assert shown(pb, "v", middles(pb, 8)) == list("abbcabbc")
    assert pb.frame_durations_ms("v") == [100, 200, 100]
    assert pb.change_times() == pytest.approx([0.0, 0.1, 0.3])
    assert [pb.step_start("v", k) for k in range(4)] == pytest.approx([0, 0.25, 0.75, 0])
    plain = Playback([Track("v", ("a", "b", "c"), "full")], fps=10)
    assert plain.frame_durations_ms("v") == [100, 100, 100]  # no holds: as before


def test_a_held_frame_blends_toward_the_next_only_in_its_last_step():
    pb = Playback([HELD], fps=10, inbetween="dissolve")
    still = pb.frame_at(0.15).views["v"]
    assert (still.snapshot_id, still.next_snapshot_id, still.blend) == ("b", "c", 0.0)
    moving = pb.frame_at(0.25).views["v"]
    assert (moving.snapshot_id, round(moving.blend, 6)) == ("b", 0.5)
    short = Playback([Track("v", ("a", "b"), "full", (0.5, 1.0))], fps=10, inbetween="dissolve")
    assert short.frame_at(0.025).views["v"].blend == pytest.approx(0.5)  # blends all its 50 ms


def test_ping_pong_holds_a_frame_each_time_it_is_played():
    pb = Playback([Track("v", tuple("abcd"), "half", (1, 3, 1, 1))], fps=10)
    assert pb.sequence("v") == (0, 1, 2, 3, 2, 1)
    assert pb.frame_durations_ms("v") == [100, 300, 100, 100, 100, 300]
    assert sum(pb.frame_durations_ms("v")) == round(pb.period * 1000) == 1000


def test_the_second_view_spreads_over_the_period_the_holds_of_the_first_make():
    first = Track("side", tuple("abcd"), "full", (1, 1, 2, 1))  # 5 steps: 0.5 s at 10 fps
    second = Track("top", tuple("wxyz"), "full", (2, 1, 1, 1))  # its own 5 steps, spread
    pb = Playback([first, second], fps=10, sync={"top": Sync(1, 1)})
    assert pb.period == pytest.approx(0.5)
    assert pb.sequence("top") == (1, 2, 3, 0)  # synced from frame x; w (held) comes last
    assert pb.frame_durations_ms("top") == [100, 100, 100, 200]
    assert sum(pb.frame_durations_ms("side")) == sum(pb.frame_durations_ms("top")) == 500
    assert shown(pb, "top", middles(pb, 5)) == list("xyzww")


def test_speed_and_phase_continuity_keep_the_holds():
    pb = Playback([HELD], fps=10).with_speed(2.0)
    assert pb.period == pytest.approx(0.2)
    assert pb.frame_durations_ms("v") == [50, 100, 50]


@pytest.mark.parametrize(
    ("holds", "message"),
    [((1.0, 2.0), "2 frame holds for 3 frames"), ((1.0, 0.0, 1.0), "positive")],
)
def test_bad_holds_are_refused(holds, message):
    with pytest.raises(ExportError, match=message):
        Playback([Track("v", ("a", "b", "c"), "full", holds)])


def test_in_betweens_share_the_last_step_of_a_held_frame():
    assert dense_holds(HELD, 1, wrap=True) == (1, 1, 3, 1, 1, 1)
    dense = Track("v", tuple("aAbBcC"), "full", dense_holds(HELD, 1, wrap=True))
    pb, denser = Playback([HELD], fps=10), Playback([dense], fps=20)
    assert denser.period == pytest.approx(pb.period)  # the cycle keeps its time
    # b (index 2 of the dense track) stands still 150 ms, then its in-between 50 ms
    assert denser.frame_durations_ms("v") == [50, 50, 150, 50, 50, 50]
    half = Track("v", tuple("abc"), "half", (1.0, 2.0, 1.0))
    assert dense_holds(half, 2, wrap=False) == (1, 1, 1, 4, 1, 1, 1)


def test_from_project_and_the_exports_honour_the_stored_holds(tmp_path):
    project = synthetic_project(tmp_path / "p", views=(("side", 4, "full"),))
    held = project.cycles["side"].order[1]
    project.holds[held] = 2.0
    pb = Playback.from_project(project, fps=10)
    assert pb.tracks[0].holds == (1.0, 2.0, 1.0, 1.0)
    out = tmp_path / "out"
    export_project(project, out, formats="sheet gif apng player godot poses", fps=10)
    sheet = json.loads((out / "sprites.json").read_text())
    assert [f["duration"] for f in sheet["frames"].values()] == [100, 200, 100, 100]
    for name in ("preview.gif", "preview.apng"):
        assert frame_delays(out / name) == [100, 200, 100, 100]
    godot = (out / "sprites.tres").read_text()
    assert [float(d) for d in _godot_durations(godot)] == [1, 2, 1, 1]
    data = player_json(out / "player.html")
    assert data["views"][0]["steps"] == [1.0, 2.0, 1.0, 1.0]
    assert data["period"] == pytest.approx(0.5)
    poses = json.loads((out / "poses.json").read_text())
    assert poses["views"][0]["step_ms"] == [100, 200, 100, 100]


def _godot_durations(text: str) -> list[str]:
    return [line.split(": ")[1].rstrip(",") for line in text.splitlines() if '"duration"' in line]


def player_json(path) -> dict:
    page = path.read_text()
    start = page.index('id="herd-data">') + len('id="herd-data">')
    return json.loads(page[start : page.index("</script>", start)])


@pytest.fixture
def saved(tmp_path):
    project = sample_project(write_photos(tmp_path / "photos"))
    save_project(project, tmp_path / "p.herd")
    return project


def test_holds_are_saved_loaded_and_shown_by_info(saved, capsys):
    sid = saved.cycles["side"].order[0]
    saved.holds = {sid: 2.5}
    save_project(saved)
    document = json.loads((saved.folder / "project.json").read_text())
    assert document["holds"] == {sid: 2.5}
    assert load_project(saved.folder).holds == {sid: 2.5}
    assert main(["info", str(saved.folder)]) == 0
    fps = saved.parameters.fps
    assert f"held: {sid} ×2.5 ({2.5 * 1000 / fps:.0f} ms)" in capsys.readouterr().out


def test_a_project_without_holds_loads_and_a_hold_of_one_is_not_written(saved):
    path = saved.folder / "project.json"
    document = json.loads(path.read_text())
    document.pop("holds", None)
    path.write_text(json.dumps(document))
    loaded = load_project(saved.folder)
    assert loaded.holds == {}
    loaded.holds = {next(iter(loaded.snapshots)): 1.0}
    save_project(loaded)
    assert json.loads(path.read_text())["holds"] == {}


@pytest.mark.parametrize(
    ("value", "error", "message"),
    [
        ({"ms": 200}, ProjectFormatError, "must be a number.*newer herdstudio"),
        ("2", ProjectFormatError, "must be a number"),
        (-1, ProjectFormatError, "out of range: a hold is 0.1 to 16"),
        (1e9, ProjectFormatError, "out of range"),
        (True, ProjectFormatError, "must be a number"),
    ],
)
def test_a_corrupt_or_newer_hold_is_a_clear_error(saved, value, error, message):
    path = saved.folder / "project.json"
    document = json.loads(path.read_text())
    sid = next(iter(document["snapshots"]))["id"]
    document["holds"] = {sid: value}
    path.write_text(json.dumps(document))
    with pytest.raises(error, match=rf"field holds\.{sid}.*{message}"):
        load_project(saved.folder)


def test_a_hold_of_a_missing_snapshot_or_not_an_object_is_refused(saved):
    path = saved.folder / "project.json"
    document = json.loads(path.read_text())
    document["holds"] = {"nobody": 2}
    path.write_text(json.dumps(document))
    with pytest.raises(ProjectReferenceError, match="holds.nobody"):
        load_project(saved.folder)
    document["holds"] = [2, 2]
    path.write_text(json.dumps(document))
    with pytest.raises(ProjectFormatError, match="field holds.*must be an object"):
        load_project(saved.folder)


def test_the_cli_export_honours_the_saved_holds(saved, tmp_path):
    order = saved.cycles["side"].order
    saved.holds = {order[1]: 3.0}
    save_project(saved)
    out = tmp_path / "cli-out"
    assert main(["export", str(saved.folder), str(out), "--formats", "sheet", "--fps", "10"]) == 0
    sheet = json.loads((out / "sprites.json").read_text())
    tag = next(t for t in sheet["meta"]["frameTags"] if t["name"] == "side")
    durations = [sheet["frames"][str(i)]["duration"] for i in range(tag["from"], tag["to"] + 1)]
    assert durations[:2] == [100, 300] and set(durations[2:]) == {100}

"""The playback model: frame at t for loop and ping-pong, speed, sync of two views, 2.5D mix."""

from __future__ import annotations

import math

import pytest

from herdstudio.core.animate.playback import Playback, Sync, Track, sync_from_link
from herdstudio.core.animate.viewmix import mix_weight
from herdstudio.core.errors import ExportError
from herdstudio.core.project.model import Cycle, Link, Project, View

HALF = Track("side", ("a", "b", "c", "d"), "half")
FULL = Track("top", ("p", "q", "r"), "full")


def shown(pb: Playback, view: str, times: list[float]) -> list[str]:
    return [pb.frame_at(t).views[view].snapshot_id for t in times]


def steps(pb: Playback, count: int, *, offset: float = 0.5) -> list[float]:
    """Times in the middle of each of ``count`` reference frames."""
    frame = 1.0 / (pb.fps * pb.speed)
    return [(k + offset) * frame for k in range(count)]


def test_half_cycle_plays_back_and_forth_by_default():
    pb = Playback([HALF], fps=10)
    assert shown(pb, "side", steps(pb, 8)) == list("abcdcbab")
    assert pb.period == pytest.approx(0.6)


def test_full_cycle_loops_by_default():
    pb = Playback([FULL], fps=4)
    assert shown(pb, "top", steps(pb, 7)) == list("pqrpqrp")
    assert pb.period == pytest.approx(0.75)


def test_modes_override_the_cycle_kind():
    loop = Playback([HALF], fps=10, mode="loop")
    assert shown(loop, "side", steps(loop, 6)) == list("abcdab")
    ping = Playback([FULL], fps=10, mode="pingpong")
    assert shown(ping, "top", steps(ping, 6)) == list("pqrqpq")


def test_two_frame_and_one_frame_cycles():
    two = Playback([Track("v", ("a", "b"), "half")], fps=2)
    assert shown(two, "v", steps(two, 4)) == list("abab")
    one = Playback([Track("v", ("a",), "full")], fps=2, inbetween="dissolve")
    ref = one.frame_at(0.3).views["v"]
    assert (ref.snapshot_id, ref.blend) == ("a", 0.0)


def test_speed_scales_time_and_changes_without_a_jump():
    slow = Playback([HALF], fps=10)
    fast = Playback([HALF], fps=10, speed=2.0)
    for t in (0.01, 0.13, 0.27, 0.41):
        assert fast.frame_at(t).views["side"].index == slow.frame_at(2 * t).views["side"].index
    changed = slow.with_speed(3.0, at=0.25)
    assert changed.phase_at(0.25) == pytest.approx(slow.phase_at(0.25))
    # after the change, phase runs three times as fast
    assert changed.phase_at(0.35) == pytest.approx((slow.phase_at(0.25) + 0.3 / 0.6) % 1)


def test_inbetween_blend_is_the_fraction_between_frames():
    pb = Playback([FULL], fps=4, inbetween="dissolve")
    ref = pb.frame_at(0.25 * 1.25).views["top"]  # a quarter into the second frame
    assert (ref.index, ref.next_index) == (1, 2)
    assert ref.blend == pytest.approx(0.25)
    assert pb.frame_at(0.25 * 1.25).blend == pytest.approx(0.25)
    wrap = pb.frame_at(0.25 * 2.5).views["top"]
    assert (wrap.index, wrap.next_index, round(wrap.blend, 6)) == (2, 0, 0.5)
    off = Playback([FULL], fps=4).frame_at(0.25 * 1.25).views["top"]
    assert (off.index, off.next_index, off.blend) == (1, 1, 0.0)


def test_two_views_of_different_lengths_stay_in_sync():
    six = Track("side", tuple("abcdef"), "half")  # plays 10 steps a period
    five = Track("top", tuple("vwxyz"), "full")  # plays 5 steps a period
    pb = Playback([six, five], fps=10)
    assert pb.period == pytest.approx(1.0)
    times = steps(pb, 30)  # three periods
    side = shown(pb, "side", times)
    top = shown(pb, "top", times)
    assert side[:10] == list("abcdefedcb")
    assert top[:10] == list("vvwwxxyyzz")
    assert side[10:] == side[:10] * 2 and top[10:] == top[:10] * 2
    for view in ("side", "top"):
        assert sum(pb.frame_durations_ms(view)) == 1000


def test_durations_are_whole_ms_and_add_up_to_the_period():
    pb = Playback([Track("v", tuple("abcdefg"), "full")], fps=12, speed=0.7)
    durations = pb.frame_durations_ms("v")
    assert all(isinstance(d, int) for d in durations)
    assert sum(durations) == round(pb.period * 1000)
    assert max(durations) - min(durations) <= 1


def link_project(shift: int, reversed_: bool) -> Project:
    project = Project()
    project.views = {"side": View("side", "a.png", "side"), "top": View("top", "b.png", "top")}
    project.cycles = {
        "side": Cycle("side", tuple("abcd"), "full", 0, {}, (), ("a", "d"), ""),
        "top": Cycle("top", tuple("wxyz"), "full", 0, {}, (), ("w", "z"), ""),
    }
    sign = -1 if reversed_ else 1
    pairs = tuple((i, (sign * i + shift) % 4) for i in range(4))
    project.link = Link(("side", "top"), shift, reversed_, (0.0,) * 4, pairs, "")
    return project


@pytest.mark.parametrize(("shift", "reversed_"), [(0, False), (1, False), (3, False), (2, True)])
def test_the_link_pairs_frames(shift, reversed_):
    pb = Playback.from_project(link_project(shift, reversed_), fps=4)
    sign = -1 if reversed_ else 1
    for k, t in enumerate(steps(pb, 8)):
        ref = pb.frame_at(t)
        assert ref.views["side"].index == k % 4
        assert ref.views["top"].index == (sign * k + shift) % 4
    assert pb.sequence("top") == tuple((sign * k + shift) % 4 for k in range(4))


def test_link_with_the_views_swapped_inverts_the_pairing():
    project = link_project(1, False)
    tracks = [Track("top", tuple("wxyz")), Track("side", tuple("abcd"))]
    sync = sync_from_link(project.link, tracks)
    assert sync == {"top": Sync(0, 1), "side": Sync(3, 1)}


def test_from_project_needs_a_cycle():
    project = link_project(0, False)
    with pytest.raises(ExportError, match="no cycle"):
        Playback.from_project(project, views=["front"])
    project.cycles.clear()
    with pytest.raises(ExportError, match="no ordered cycle"):
        Playback.from_project(project)


def test_view_mix_crossfades_between_the_axes():
    pb = Playback([HALF, FULL], axes={"side": "side", "top": "top"}, crossfade=30)
    assert pb.axis_angle == pytest.approx(90)
    assert pb.view_mix(0).weights == {"side": 1.0, "top": 0.0}
    assert pb.view_mix(90).weights == {"side": 0.0, "top": 1.0}
    assert pb.view_mix(30).weights["top"] == 0.0  # outside the 30-degree band around 45
    assert pb.view_mix(45).weights["top"] == pytest.approx(0.5)
    assert pb.view_mix(55).primary == "top" and pb.view_mix(35).primary == "side"
    weights = [pb.view_mix(a).weights["top"] for a in range(0, 91, 3)]
    assert weights == sorted(weights)
    assert all(math.isclose(sum(pb.view_mix(a).weights.values()), 1.0) for a in range(0, 91, 5))
    assert pb.view_mix(-20).angle == 0 and pb.view_mix(200).angle == pytest.approx(90)


def test_view_mix_hard_switch_custom_axes_and_one_view():
    assert mix_weight(44.9, 90, 0) == 0.0 and mix_weight(45.1, 90, 0) == 1.0
    pb = Playback([HALF, FULL], axes={"side": (0, 0, 1), "top": (0, 1, 1)})
    assert pb.axis_angle == pytest.approx(45)
    single = Playback([HALF])
    assert single.view_mix(60).weights == {"side": 1.0}


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"fps": 0}, "frames per second"),
        ({"speed": -1}, "speed"),
        ({"mode": "bounce"}, "play mode"),
        ({"inbetween": "tween"}, "in-between"),
    ],
)
def test_bad_settings_are_refused(kwargs, message):
    with pytest.raises(ExportError, match=message):
        Playback([HALF], **kwargs)


def test_empty_or_duplicate_tracks_are_refused():
    with pytest.raises(ExportError):
        Playback([])
    with pytest.raises(ExportError):
        Playback([Track("v", ())])
    with pytest.raises(ExportError, match="same view"):
        Playback([HALF, HALF])

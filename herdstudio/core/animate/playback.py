"""The playback model: which frame of each view, and which in-between, to show at time t.

Every view plays a *sequence* of its cycle's frames: ``"loop"`` plays ``0 .. n-1`` and
wraps, ``"pingpong"`` plays ``0 .. n-1 .. 1`` (a half cycle played back and forth, the
"made full" cycle of the report, §4.1); ``"auto"`` picks ping-pong for a half cycle and
loop for a full one. All views share one *phase* in [0, 1): one period is the reference
view's sequence at ``fps * speed`` frames per second, and every other view covers its own
sequence in the same time, so views of different lengths stay in sync. A ``Link``
shifts (and may reverse) the second view; its shift is snapped to a whole frame.

Frames may be *held* (Aseprite's per-frame duration): a track's ``holds`` give each
frame's length in frame steps (2 shows it twice as long). A view's period is then a
cumulative timeline of its played steps; the reference view's holds add up to the
period, and every other view spreads its own timeline over the same period. A held
frame stands still first and blends toward the next frame only in its last step.

The 2.5D view: for a viewing angle between the two views' axes, ``view_mix`` says which
view's sprite to show, or how much of each to cross-fade. The GUI's playback panel and
the exported player only ask this model; nothing here draws.

>>> pb = Playback([Track("side", ("a", "b", "c"), "half")], fps=10)
>>> [pb.frame_at(k / 10).views["side"].snapshot_id for k in range(5)]
['a', 'b', 'c', 'b', 'a']
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from herdstudio.core.errors import ExportError
from herdstudio.core.pose.kinematics import view_axis_vector
from herdstudio.core.project.holds import frame_holds
from herdstudio.core.project.model import CycleKind, Link, Project, ViewAxis

PlayMode = Literal["auto", "loop", "pingpong"]
Inbetween = Literal["none", "dissolve", "morph"]
PLAY_MODES = ("auto", "loop", "pingpong")
INBETWEENS = ("none", "dissolve", "morph")


@dataclass(frozen=True, slots=True)
class Track:
    """One view's frames (snapshot ids in cycle order), its cycle kind and frame holds.

    ``holds`` gives each frame's length in frame steps, in cycle order (empty: all 1).
    """

    view: str
    frames: tuple[str, ...]
    kind: CycleKind = "full"
    holds: tuple[float, ...] = ()

    def hold(self, index: int) -> float:
        """The length of frame ``index`` (cycle order) in frame steps."""
        return self.holds[index] if self.holds else 1.0

    def sequence(self, mode: PlayMode = "auto") -> tuple[int, ...]:
        """Frame indices of one period: loop ``0..n-1``; ping-pong ``0..n-1..1``."""
        n = len(self.frames)
        pingpong = mode == "pingpong" or (mode == "auto" and self.kind == "half")
        if not pingpong or n < 3:
            return tuple(range(n))
        return tuple(range(n)) + tuple(range(n - 2, 0, -1))


@dataclass(frozen=True, slots=True)
class Sync:
    """How a view follows the shared phase: sequence position ``start + direction * phase * P``."""

    start: int = 0
    direction: int = 1


@dataclass(frozen=True, slots=True)
class ViewFrame:
    """What one view shows: frame ``index`` blended toward ``next_index`` by ``blend``.

    Indices are into the track's frames (cycle order); ``step`` is the position in the
    played sequence. With in-betweens off, ``blend`` is 0 and ``next_index == index``.
    """

    view: str
    index: int
    next_index: int
    blend: float
    snapshot_id: str
    next_snapshot_id: str
    step: int


@dataclass(frozen=True, slots=True)
class FrameRef:
    """All views at one instant: ``views[view_id]`` and the shared ``phase`` in [0, 1)."""

    t: float
    phase: float
    views: Mapping[str, ViewFrame]

    @property
    def blend(self) -> float:
        """The reference (first) view's in-between blend."""
        return next(iter(self.views.values())).blend


@dataclass(frozen=True, slots=True)
class ViewMix:
    """Cross-fade weights of the views for one viewing angle; ``primary`` weighs most."""

    angle: float
    weights: Mapping[str, float]
    primary: str


class Playback:
    """Frame and blend at time t for one or more views played in sync.

    ``tracks[0]`` is the reference view. ``sync`` (per view id) defaults to all views
    starting together; ``Playback.from_project`` derives it from the project's link.
    ``axes`` (view id -> axis) and ``crossfade`` (degrees) drive ``view_mix``.
    Instances are immutable; ``with_speed`` / ``with_mode`` return new ones.
    """

    def __init__(
        self,
        tracks: Sequence[Track],
        *,
        fps: float = 12.0,
        speed: float = 1.0,
        mode: PlayMode = "auto",
        inbetween: Inbetween = "none",
        sync: Mapping[str, Sync] | None = None,
        axes: Mapping[str, ViewAxis] | None = None,
        crossfade: float = 30.0,
        t0: float = 0.0,
        phase0: float = 0.0,
    ) -> None:
        if not tracks or any(not track.frames for track in tracks):
            raise ExportError("playback needs at least one view with at least one frame")
        if len({track.view for track in tracks}) != len(tracks):
            raise ExportError("playback got the same view twice")
        if not (math.isfinite(fps) and fps > 0):
            raise ExportError(f"frames per second must be positive, got {fps}")
        if not (math.isfinite(speed) and speed > 0):
            raise ExportError(f"speed must be positive, got {speed}")
        if mode not in PLAY_MODES:
            raise ExportError(f"play mode must be one of {PLAY_MODES}, got {mode!r}")
        if inbetween not in INBETWEENS:
            raise ExportError(f"in-between must be one of {INBETWEENS}, got {inbetween!r}")
        for track in tracks:
            _check_holds(track)
        self.tracks = tuple(tracks)
        self.fps, self.speed, self.mode, self.inbetween = float(fps), float(speed), mode, inbetween
        self.sync = {t.view: (sync or {}).get(t.view, Sync()) for t in self.tracks}
        self.axes = dict(axes or {})
        self.crossfade = float(crossfade)
        self.t0, self.phase0 = float(t0), float(phase0)
        self._sequences = {t.view: t.sequence(mode) for t in self.tracks}
        self._played = {
            t.view: _played(self._sequences[t.view], self.sync[t.view]) for t in self.tracks
        }
        self._starts = {
            t.view: tuple(itertools.accumulate(map(t.hold, self._played[t.view]), initial=0.0))
            for t in self.tracks
        }

    @classmethod
    def from_project(
        cls,
        project: Project,
        *,
        views: Sequence[str] | None = None,
        fps: float | None = None,
        speed: float = 1.0,
        mode: PlayMode = "auto",
        inbetween: Inbetween = "none",
        crossfade: float = 30.0,
    ) -> Playback:
        """Tracks from the project's cycles (in ``project.views`` order), synced by its link.

        Parameters
        ----------
        project : Project
            Read only: its cycles, frame holds (``project.holds``), link and view axes.
        views : sequence of str, optional
            The views to play, the first the reference (default: every view with a cycle).
        fps : float, optional
            Frame steps per second (default: the project's ``fps`` parameter).
        speed, mode, inbetween, crossfade
            As for ``Playback``.

        Returns
        -------
        Playback

        Raises
        ------
        ExportError
            A view without a cycle, or no cycle at all.
        """
        tracks = []
        for view_id in views or [v for v in project.views if v in project.cycles]:
            cycle = project.cycles.get(view_id)
            if cycle is None:
                raise ExportError(f"view {view_id!r} has no cycle yet: order it first")
            order = tuple(cycle.order)
            tracks.append(Track(view_id, order, cycle.kind, frame_holds(project, order)))
        if not tracks:
            raise ExportError("the project has no ordered cycle to play")
        sync = sync_from_link(project.link, tracks, mode) if project.link else None
        return cls(
            tracks,
            fps=project.parameters.fps if fps is None else fps,
            speed=speed,
            mode=mode,
            inbetween=inbetween,
            sync=sync,
            axes={t.view: project.views[t.view].axis for t in tracks},
            crossfade=crossfade,
        )

    # -- timing ---------------------------------------------------------------------

    @property
    def views(self) -> tuple[str, ...]:
        return tuple(track.view for track in self.tracks)

    def sequence(self, view: str) -> tuple[int, ...]:
        """The frame indices one period of ``view`` plays, from phase 0 on."""
        return self._played[view]

    def length(self, view: str) -> float:
        """The frame steps one period of ``view`` plays: its played frames' holds added up."""
        return self._starts[view][-1]

    def step_start(self, view: str, step: int) -> float:
        """The phase in [0, 1) at which step ``step`` of ``view``'s played sequence begins.

        Parameters
        ----------
        view : str
            A view id of the playback.
        step : int
            A position in ``sequence(view)`` (taken modulo its length).

        Returns
        -------
        float
            The phase where that step is first shown.
        """
        starts = self._starts[view]
        return starts[step % (len(starts) - 1)] / starts[-1]

    @property
    def period(self) -> float:
        """Seconds of one period: the reference view's frame steps at ``fps * speed``."""
        return self.length(self.tracks[0].view) / (self.fps * self.speed)

    def phase_at(self, t: float) -> float:
        """The shared phase in [0, 1) at time ``t`` (seconds)."""
        return (self.phase0 + (t - self.t0) / self.period) % 1.0

    def frame_at(self, t: float) -> FrameRef:
        """Every view's frame and in-between blend at time ``t``."""
        phase = self.phase_at(t)
        frames = {track.view: self._view_frame(track, phase) for track in self.tracks}
        return FrameRef(float(t), phase, frames)

    def _view_frame(self, track: Track, phase: float) -> ViewFrame:
        """The played step of ``track`` at ``phase`` on its cumulative timeline."""
        played, starts = self.sequence(track.view), self._starts[track.view]
        p = len(played)
        u = phase * starts[-1]
        step = bisect.bisect_right(starts, u + 1e-9) - 1
        if step >= p:  # the very end of the period is its start
            step, u = 0, 0.0
        hold = starts[step + 1] - starts[step]
        moving = min(hold, 1.0)  # a held frame blends only in its last step
        blend = min(max((u - starts[step] - (hold - moving)) / moving, 0.0), 1.0)
        nxt = (step + 1) % p
        if self.inbetween == "none" or p == 1:
            nxt, blend = step, 0.0
        index, next_index = played[step], played[nxt]
        return ViewFrame(
            track.view,
            index,
            next_index,
            float(blend),
            track.frames[index],
            track.frames[next_index],
            step,
        )

    def frame_durations_ms(self, view: str) -> list[int]:
        """Whole-millisecond durations of one period's steps of ``view``, in played order.

        Each step lasts its frame's hold; rounding is cumulative, so the durations add up
        to the period and views of different lengths never drift apart.

        Parameters
        ----------
        view : str
            A view id of the playback.

        Returns
        -------
        list of int
            One duration per step of ``sequence(view)``.
        """
        starts = self._starts[view]
        total = self.period * 1000.0
        edges = [round(total * start / starts[-1]) for start in starts]
        return [b - a for a, b in zip(edges, edges[1:], strict=False)]

    def change_times(self) -> list[float]:
        """Times in [0, period) at which any view's shown frame changes (GIF timing).

        Returns
        -------
        list of float
            Sorted seconds from the period's start, 0 first.
        """
        times = set()
        for track in self.tracks:
            starts = self._starts[track.view]
            times.update(round(self.period * a / starts[-1], 9) for a in starts[:-1])
        return sorted(times)

    def with_speed(self, speed: float, *, at: float = 0.0) -> Playback:
        """The same playback at a new speed, continuous at time ``at`` (no jump)."""
        return self._replace(speed=speed, t0=at, phase0=self.phase_at(at))

    def with_mode(self, mode: PlayMode) -> Playback:
        return self._replace(mode=mode)

    def with_inbetween(self, inbetween: Inbetween) -> Playback:
        return self._replace(inbetween=inbetween)

    def _replace(self, **changes: object) -> Playback:
        args = {
            "fps": self.fps,
            "speed": self.speed,
            "mode": self.mode,
            "inbetween": self.inbetween,
            "sync": self.sync,
            "axes": self.axes,
            "crossfade": self.crossfade,
            "t0": self.t0,
            "phase0": self.phase0,
        }
        args.update(changes)
        return Playback(self.tracks, **args)  # type: ignore[arg-type]

    # -- 2.5D -----------------------------------------------------------------------

    @property
    def axis_angle(self) -> float:
        """Degrees between the first two views' axes (0 with a single view)."""
        if len(self.tracks) < 2:
            return 0.0
        a, b = (axis_vector(self.axes.get(t.view, "side")) for t in self.tracks[:2])
        return math.degrees(math.acos(float(np.clip(np.dot(a, b), -1.0, 1.0))))

    def view_mix(self, angle: float) -> ViewMix:
        """Weights of the first two views at ``angle`` degrees from the first view's axis.

        The nearer view is shown alone except within ``crossfade`` degrees around the
        midway angle, where the two cross-fade smoothly. Angles are clamped to
        [0, axis_angle]; with one view, it always has weight 1.
        """
        first = self.tracks[0].view
        span = self.axis_angle
        if len(self.tracks) < 2 or span <= 0:
            return ViewMix(float(angle), {first: 1.0}, first)
        second = self.tracks[1].view
        a = min(max(float(angle), 0.0), span)
        w = mix_weight(a, span, self.crossfade)
        weights = {first: 1.0 - w, second: w}
        return ViewMix(a, weights, second if w > 0.5 else first)


def mix_weight(angle: float, span: float, crossfade: float) -> float:
    """Weight of the second view: 0 near the first axis, 1 near the second, smoothstep between."""
    width = min(max(crossfade, 0.0), span)
    mid = span / 2.0
    if width <= 0:
        return 0.0 if angle < mid else 1.0
    x = min(max((angle - (mid - width / 2.0)) / width, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


def axis_vector(axis: ViewAxis) -> np.ndarray:
    """Unit animal-to-camera direction of a named or custom axis (``kinematics``' convention)."""
    return view_axis_vector(axis)


def sync_from_link(link: Link, tracks: Sequence[Track], mode: PlayMode = "auto") -> dict[str, Sync]:
    """Per-view ``Sync`` from a link between two views (others start at 0).

    ``link.pairs[i] = (i0, i1)`` pairs positions of the two made-full cycles resampled to
    ``L = len(pairs)``: the second view starts where the pairing of the reference view's
    start points and runs in the direction the pairs run, snapped to a whole frame.
    """
    by_view = {t.view: t for t in tracks}
    if not link.pairs or any(v not in by_view for v in link.views):
        return {}
    ref = tracks[0].view
    pairs = np.asarray(link.pairs, dtype=np.int64)
    length = len(pairs)
    if link.views[0] == ref:
        other, here, there = link.views[1], pairs[:, 0], pairs[:, 1]
    elif link.views[1] == ref:
        other, here, there = link.views[0], pairs[:, 1], pairs[:, 0]
    else:
        return {}
    direction = -1 if link.reversed else 1
    if length >= 2:
        step_here = (here[1] - here[0]) % length
        step_there = (there[1] - there[0]) % length
        direction = 1 if step_here == step_there else -1
    # the position of the other view when the reference view is at its position 0
    start_fraction = (there[0] - direction * here[0]) / length
    p = len(by_view[other].sequence(mode))
    return {ref: Sync(), other: Sync(int(round(start_fraction * p)) % p, direction)}


def _played(sequence: tuple[int, ...], sync: Sync) -> tuple[int, ...]:
    """A sequence as a synced view plays it: from ``sync.start``, in ``sync.direction``."""
    p = len(sequence)
    return tuple(sequence[(sync.start + sync.direction * k) % p] for k in range(p))


def _check_holds(track: Track) -> None:
    """A track's holds: one positive, finite number of frame steps per frame (or none)."""
    if track.holds and len(track.holds) != len(track.frames):
        raise ExportError(
            f"view {track.view!r} has {len(track.holds)} frame holds for {len(track.frames)} frames"
        )
    if not all(math.isfinite(h) and h > 0 for h in track.holds):
        raise ExportError(f"view {track.view!r}: a frame hold must be a positive number of steps")


def replace_sync(playback: Playback, view: str, sync: Sync) -> Playback:
    """A copy of ``playback`` with one view's sync changed (e.g. a manual phase nudge)."""
    return playback._replace(sync={**playback.sync, view: sync})


__all__ = [
    "FrameRef",
    "Playback",
    "Sync",
    "Track",
    "ViewFrame",
    "ViewMix",
    "axis_vector",
    "mix_weight",
    "replace_sync",
    "sync_from_link",
]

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
view's sprite to show, or how much of each to cross-fade (``viewmix``). The GUI's
playback panel and the exported player only ask this model; nothing here draws.

>>> pb = Playback([Track("side", ("a", "b", "c"), "half")], fps=10)
>>> [pb.frame_at(k / 10).views["side"].snapshot_id for k in range(5)]
['a', 'b', 'c', 'b', 'a']
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from herdstudio.core.animate.timeline import step_at, step_durations_ms, step_starts
from herdstudio.core.animate.tracks import (
    INBETWEENS,
    PLAY_MODES,
    FrameRef,
    Inbetween,
    PlayMode,
    Sync,
    Track,
    ViewFrame,
    check_holds,
    played_sequence,
    sync_from_link,
)
from herdstudio.core.animate.viewmix import ViewMix, axis_angle, view_mix
from herdstudio.core.errors import ExportError
from herdstudio.core.project.holds import frame_holds
from herdstudio.core.project.model import Project, ViewAxis


class Playback:
    """Frame and blend at time t for one or more views played in sync.

    Instances are immutable; ``with_speed`` / ``with_mode`` return new ones.

    Parameters
    ----------
    tracks : sequence of Track
        The views, ``tracks[0]`` the reference whose frame steps (holds added up) make
        the period.
    fps : float
        Frame steps per second at speed 1.
    speed : float
        Playback speed factor.
    mode : {"auto", "loop", "pingpong"}
        How a cycle plays (``Track.sequence``).
    inbetween : {"none", "dissolve", "morph"}
        ``"none"``: every ``ViewFrame.blend`` is 0.
    sync : mapping of str to Sync, optional
        Per view id (default: every view starts together); ``from_project`` derives it
        from the project's link.
    axes : mapping of str to view axis, optional
        View id to axis, for ``view_mix``.
    crossfade : float
        Degrees of the 2.5D cross-fade (``viewmix.mix_weight``).
    t0, phase0 : float
        The phase at time ``t0`` is ``phase0`` (a speed change keeps the phase).

    Raises
    ------
    ExportError
        No view or an empty one, a view twice, a non-positive fps or speed, an unknown
        mode or in-between, or holds that do not match the frames.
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
            check_holds(track)
        self.tracks = tuple(tracks)
        self.fps, self.speed, self.mode, self.inbetween = float(fps), float(speed), mode, inbetween
        self.sync = {t.view: (sync or {}).get(t.view, Sync()) for t in self.tracks}
        self.axes = dict(axes or {})
        self.crossfade = float(crossfade)
        self.t0, self.phase0 = float(t0), float(phase0)
        self._sequences = {t.view: t.sequence(mode) for t in self.tracks}
        self._played = {
            t.view: played_sequence(self._sequences[t.view], self.sync[t.view]) for t in self.tracks
        }
        self._starts = {t.view: step_starts(map(t.hold, self._played[t.view])) for t in self.tracks}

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
        """The view ids, the reference first."""
        return tuple(track.view for track in self.tracks)

    def sequence(self, view: str) -> tuple[int, ...]:
        """The frame indices one period of ``view`` plays, from phase 0 on.

        Parameters
        ----------
        view : str
            A view id of the playback.

        Returns
        -------
        tuple of int
            Cycle indices, synced (``tracks.played_sequence``).
        """
        return self._played[view]

    def length(self, view: str) -> float:
        """The frame steps one period of ``view`` plays: its played frames' holds added up.

        Parameters
        ----------
        view : str
            A view id of the playback.

        Returns
        -------
        float
            The sequence's length when nothing is held.
        """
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
        """The shared phase in [0, 1) at time ``t``.

        Parameters
        ----------
        t : float
            Seconds.

        Returns
        -------
        float
        """
        return (self.phase0 + (t - self.t0) / self.period) % 1.0

    def frame_at(self, t: float) -> FrameRef:
        """Every view's frame and in-between blend at time ``t``.

        Parameters
        ----------
        t : float
            Seconds.

        Returns
        -------
        FrameRef
        """
        phase = self.phase_at(t)
        frames = {track.view: self._view_frame(track, phase) for track in self.tracks}
        return FrameRef(float(t), phase, frames)

    def _view_frame(self, track: Track, phase: float) -> ViewFrame:
        """The played step of ``track`` at ``phase`` on its cumulative timeline."""
        played, starts = self.sequence(track.view), self._starts[track.view]
        p = len(played)
        step, blend = step_at(starts, phase * starts[-1])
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

        Each step lasts its frame's hold (``timeline.step_durations_ms``).

        Parameters
        ----------
        view : str
            A view id of the playback.

        Returns
        -------
        list of int
            One duration per step of ``sequence(view)``; they add up to the period.
        """
        return step_durations_ms(self._starts[view], self.period * 1000.0)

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
        """The same playback at a new speed, continuous at time ``at`` (no jump).

        Parameters
        ----------
        speed : float
            The new speed factor, above 0.
        at : float
            The time (seconds) whose phase the new playback keeps.

        Returns
        -------
        Playback
        """
        return self._replace(speed=speed, t0=at, phase0=self.phase_at(at))

    def with_mode(self, mode: PlayMode) -> Playback:
        """The same playback in another mode (``"auto"``, ``"loop"`` or ``"pingpong"``)."""
        return self._replace(mode=mode)

    def with_inbetween(self, inbetween: Inbetween) -> Playback:
        """The same playback with other in-betweens (``"none"``, ``"dissolve"``, ``"morph"``)."""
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
        return axis_angle([self.axes.get(t.view, "side") for t in self.tracks[:2]])

    def view_mix(self, angle: float) -> ViewMix:
        """Weights of the first two views at ``angle`` degrees from the first view's axis
        (see ``viewmix.view_mix``)."""
        views = self.views[:2]
        return view_mix(views, self.axis_angle, float(angle), self.crossfade)


def replace_sync(playback: Playback, view: str, sync: Sync) -> Playback:
    """A copy of ``playback`` with one view's sync changed (e.g. a manual phase nudge).

    Parameters
    ----------
    playback : Playback
        Unchanged.
    view : str
        A view id of the playback.
    sync : Sync
        Its new start and direction.

    Returns
    -------
    Playback
    """
    return playback._replace(sync={**playback.sync, view: sync})


__all__ = [
    "INBETWEENS",
    "PLAY_MODES",
    "FrameRef",
    "Inbetween",
    "PlayMode",
    "Playback",
    "Sync",
    "Track",
    "ViewFrame",
    "replace_sync",
    "sync_from_link",
]

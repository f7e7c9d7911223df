"""What the playback model plays: each view's track, how it is synced, and what it shows.

A ``Track`` is one view's frames in cycle order with its cycle kind and frame holds; its
``sequence`` is one period of frame indices (loop or ping-pong). A ``Sync`` starts a view
part-way into its sequence, forward or backward, as the project's link pairs the views
(``sync_from_link``). ``ViewFrame`` and ``FrameRef`` are what ``Playback.frame_at`` answers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from herdstudio.core.errors import ExportError
from herdstudio.core.project.model import CycleKind, Link

PlayMode = Literal["auto", "loop", "pingpong"]
Inbetween = Literal["none", "dissolve", "morph"]
PLAY_MODES = ("auto", "loop", "pingpong")
INBETWEENS = ("none", "dissolve", "morph")


@dataclass(frozen=True, slots=True)
class Track:
    """One view's frames, its cycle kind and its frame holds.

    Parameters
    ----------
    view : str
        The view id.
    frames : tuple of str
        Snapshot ids in cycle order.
    kind : {"half", "full"}
        A half cycle plays back and forth in ``"auto"`` mode; a full one loops.
    holds : tuple of float
        Each frame's length in frame steps, in cycle order (empty: every frame 1).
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
    """How a view follows the shared phase: it plays its sequence from ``start`` on.

    Parameters
    ----------
    start : int
        The sequence position shown at phase 0.
    direction : {1, -1}
        Forward through the sequence, or backward.
    """

    start: int = 0
    direction: int = 1


@dataclass(frozen=True, slots=True)
class ViewFrame:
    """What one view shows: frame ``index`` blended toward ``next_index`` by ``blend``.

    Parameters
    ----------
    view : str
        The view id.
    index, next_index : int
        Frames of the track (cycle order); equal with in-betweens off.
    blend : float
        In [0, 1]; 0 with in-betweens off and while a held frame stands still.
    snapshot_id, next_snapshot_id : str
        The two frames' snapshot ids.
    step : int
        The position in the played sequence (``Playback.sequence``).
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
    """All views at one instant.

    Parameters
    ----------
    t : float
        The time asked for, in seconds.
    phase : float
        The shared phase in [0, 1).
    views : mapping of str to ViewFrame
        What each view shows, the reference view first.
    """

    t: float
    phase: float
    views: Mapping[str, ViewFrame]

    @property
    def blend(self) -> float:
        """The reference (first) view's in-between blend."""
        return next(iter(self.views.values())).blend


def sync_from_link(link: Link, tracks: Sequence[Track], mode: PlayMode = "auto") -> dict[str, Sync]:
    """Per-view ``Sync`` from a link between two views (others start at 0).

    ``link.pairs[i] = (i0, i1)`` pairs positions of the two made-full cycles resampled to
    ``L = len(pairs)``: the second view starts where the pairing of the reference view's
    start points and runs in the direction the pairs run, snapped to a whole frame.

    Parameters
    ----------
    link : Link
        The project's link.
    tracks : sequence of Track
        The views played, ``tracks[0]`` the reference.
    mode : {"auto", "loop", "pingpong"}
        How the cycles play (the other view's sequence length).

    Returns
    -------
    dict of str to Sync
        Empty when the link does not join the reference view to another played view.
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


def played_sequence(sequence: tuple[int, ...], sync: Sync) -> tuple[int, ...]:
    """A sequence as a synced view plays it: from ``sync.start``, in ``sync.direction``.

    Parameters
    ----------
    sequence : tuple of int
        Frame indices of one period (``Track.sequence``).
    sync : Sync
        Where and which way the view starts.

    Returns
    -------
    tuple of int
        The same indices in the order they are shown from phase 0.
    """
    p = len(sequence)
    return tuple(sequence[(sync.start + sync.direction * k) % p] for k in range(p))


def check_holds(track: Track) -> None:
    """Refuse a track whose holds are not one positive, finite number of steps per frame.

    Parameters
    ----------
    track : Track
        Its ``holds`` may be empty (every frame 1).

    Raises
    ------
    ExportError
        A count of holds other than the frames', or a hold that is not positive.
    """
    if track.holds and len(track.holds) != len(track.frames):
        raise ExportError(
            f"view {track.view!r} has {len(track.holds)} frame holds for {len(track.frames)} frames"
        )
    if not all(math.isfinite(h) and h > 0 for h in track.holds):
        raise ExportError(f"view {track.view!r}: a frame hold must be a positive number of steps")

"""Exported in-betweens: denser sprite sets and the playback that plays them in the same time.

With ``count`` in-betweens per step, every step ``a -> b`` a view plays gains ``count``
frames made by ``morph`` (cross-dissolve or thin-plate-spline morph), and the frame rate
is multiplied by ``count + 1``, so the period and the sync between views are unchanged.
A ping-pong view gains in-betweens between neighbours only (played back and forth, they
serve both directions); a looping view also gains the step from its last frame back to
its first.

A held frame (``Track.holds``) keeps its length: it stands still for all but its last
step, and that step is shared with the in-betweens after it, as in ``Playback``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

from herdstudio.core.animate.morph import Morph, MorphMethod, cross_dissolve
from herdstudio.core.animate.playback import Playback, Sync, Track
from herdstudio.core.animate.sprite_set import Sprite, SpriteSet
from herdstudio.core.errors import ExportError
from herdstudio.core.project.model import Progress

MAX_INBETWEENS = 8


def with_inbetweens(
    sprite_sets: Mapping[str, SpriteSet],
    playback: Playback,
    *,
    method: MorphMethod,
    count: int = 1,
    progress: Progress | None = None,
) -> tuple[dict[str, SpriteSet], Playback]:
    """Sprite sets with ``count`` in-betweens per step, and the matching playback.

    Parameters
    ----------
    sprite_sets : mapping of str to SpriteSet
        Each view's sprites in cycle order.
    playback : Playback
        The timing the in-betweens are fitted into.
    method : {"dissolve", "morph"}
        A cross-dissolve of premultiplied RGBA, or a thin-plate-spline morph between the
        matched outlines.
    count : int
        In-betweens per step, 1 to ``MAX_INBETWEENS``.
    progress : callable ``(done, total) -> None``, optional
        May raise ``Cancelled``.

    Returns
    -------
    sprite_sets : dict of str to SpriteSet
        The sprites with the in-betweens inserted (``Sprite.between`` names each pair).
    playback : Playback
        The same period and sync at ``count + 1`` times the frame rate.

    Raises
    ------
    ExportError
        ``count`` out of range.
    """
    if not 1 <= count <= MAX_INBETWEENS:
        raise ExportError(f"in-betweens per step must be 1 to {MAX_INBETWEENS}, got {count}")
    factor = count + 1
    sets: dict[str, SpriteSet] = {}
    tracks = []
    for i, track in enumerate(playback.tracks):
        looping = len(track.sequence(playback.mode)) == len(track.frames)
        sets[track.view] = _expand(sprite_sets[track.view], method, count, wrap=looping)
        kind = "full" if looping else "half"
        holds = dense_holds(track, count, wrap=looping) if track.holds else ()
        tracks.append(Track(track.view, sets[track.view].snapshot_ids, kind, holds))
        if progress is not None:
            progress(i + 1, len(playback.tracks))
    # position k of a loop or a ping-pong sequence becomes k * factor in the denser one
    sync = {view: Sync(s.start * factor, s.direction) for view, s in playback.sync.items()}
    dense = Playback(
        tracks,
        fps=playback.fps * factor,
        speed=playback.speed,
        mode="auto",
        inbetween="none",
        sync=sync,
        axes=playback.axes,
        crossfade=playback.crossfade,
    )
    return sets, dense


def dense_holds(track: Track, count: int, *, wrap: bool) -> tuple[float, ...]:
    """The holds of a track's frames once ``count`` in-betweens follow each frame.

    In steps of the denser playback (``count + 1`` to an original step): a frame held
    ``h`` steps moves toward the next frame during its last ``m = min(h, 1)`` steps, which
    the frame and its in-betweens share; it stands still for the rest. (A ping-pong
    plays the in-betweens both ways, so there a hold under 1 step at either end shifts
    the period by a fraction of a step.)

    Parameters
    ----------
    track : Track
        The original frames and their holds.
    count : int
        In-betweens after each frame.
    wrap : bool
        Whether the last frame is followed by in-betweens toward the first (a loop).

    Returns
    -------
    tuple of float
        One hold per frame of the denser track, in its order.
    """
    factor = count + 1
    frames = len(track.frames)
    pairs = frames if wrap and frames > 1 else frames - 1
    holds: list[float] = []
    for k in range(frames):
        hold = track.hold(k)
        moving = min(hold, 1.0)
        holds.append((hold - moving) * factor + moving)
        holds += [moving] * (count if k < pairs else 0)
    return tuple(holds)


def _expand(sprites: SpriteSet, method: MorphMethod, count: int, *, wrap: bool) -> SpriteSet:
    """The frames with ``count`` in-betweens after each (and after the last if ``wrap``)."""
    frames = sprites.sprites
    pairs = len(frames) if wrap and len(frames) > 1 else len(frames) - 1
    out: list[Sprite] = []
    for k, sprite in enumerate(frames):
        out.append(sprite)
        if k >= pairs:
            continue
        nxt = frames[(k + 1) % len(frames)]
        blend = Morph(sprite.rgba, nxt.rgba) if method == "morph" else None
        for j in range(1, count + 1):
            t = j / (count + 1)
            rgba = blend.at(t) if blend is not None else cross_dissolve(sprite.rgba, nxt.rgba, t)
            name = f"{sprite.snapshot_id}~{nxt.snapshot_id}@{t:.3f}"
            out.append(Sprite(name, rgba, (sprite.snapshot_id, nxt.snapshot_id, t)))
    return replace(sprites, sprites=tuple(out))

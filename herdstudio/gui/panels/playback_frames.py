"""Images for the playback panel: sprites and in-betweens as QImages, cached.

The sprites come from ``core.sprites.build_sprites`` and the in-betweens from
``core.morph``; this module only caches them for painting. Cross-dissolves are cheap and
made on demand; morphs are prepared ahead in a background job (``prepare_morphs``) at a
few fixed blends, and until they are ready a dissolve stands in. ``filmstrip_entries``
marks the frames whose alignment is doubtful (``SpriteSet.doubtful``) in the filmstrip.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence

import numpy as np
from PySide6.QtGui import QColor, QImage, QPainter, QPen, QPixmap

from herdstudio.core.animate.morph import Morph, cross_dissolve
from herdstudio.core.animate.playback import Playback, ViewFrame
from herdstudio.core.animate.sprite_set import SpriteSet
from herdstudio.core.project.model import Progress
from herdstudio.gui.imaging import to_qimage

MORPH_STEPS = 4
"""Morph in-betweens are prepared at blends k / MORPH_STEPS, k = 1 .. MORPH_STEPS - 1."""
DISSOLVE_STEPS = 8
"""Dissolve blends are rounded to 1 / DISSOLVE_STEPS so that the cache stays small."""

BLEND_CACHE = 192
"""In-between images kept (a few cycles' worth at playback size)."""

MorphTable = dict[tuple[str, str, str, int], np.ndarray]
DOUBTFUL_COLOR = QColor(214, 40, 40)
"""Frame drawn around the thumbnail of a frame whose alignment is doubtful."""


def filmstrip_entries(
    frames: Sequence[str],
    thumbnail: Callable[[str], QPixmap],
    doubtful: Mapping[str, str],
    holds: Sequence[float] = (),
) -> list[tuple[str, str, QPixmap, str]]:
    """``(id, caption, thumbnail, tooltip)`` per cycle frame; a held frame's caption shows
    its hold (``2 ×3``); doubtful frames get a red frame, a ``!`` after their number and
    the reason in the tooltip."""
    entries = []
    for k, sid in enumerate(frames):
        pixmap, reason = thumbnail(sid), doubtful.get(sid, "")
        hold = holds[k] if holds else 1.0
        number = str(k + 1) if hold == 1.0 else f"{k + 1} ×{hold:g}"
        if not reason:
            entries.append((sid, number, pixmap, sid))
            continue
        marked = QPixmap(pixmap)
        painter = QPainter(marked)
        painter.setPen(QPen(DOUBTFUL_COLOR, 3))
        painter.drawRect(1, 1, marked.width() - 3, marked.height() - 3)
        painter.end()
        entries.append((sid, f"{number} !", marked, f"{sid}: alignment doubtful: {reason}"))
    return entries


def morph_pairs(playback: Playback) -> list[tuple[str, str, str]]:
    """Every (view, snapshot, next snapshot) step the playback can show, once per pair.

    A step played backwards (ping-pong) reuses the forward morph at ``1 - blend``.
    """
    pairs: list[tuple[str, str, str]] = []
    for track in playback.tracks:
        seq = playback.sequence(track.view)
        for k, index in enumerate(seq):
            step = (track.view, track.frames[index], track.frames[seq[(k + 1) % len(seq)]])
            reverse = (step[0], step[2], step[1])
            if step[1] != step[2] and step not in pairs and reverse not in pairs:
                pairs.append(step)
    return pairs


def prepare_morphs(
    sets: Mapping[str, SpriteSet], playback: Playback, progress: Progress | None = None
) -> MorphTable:
    """The morph in-betweens of every step, at the fixed blends (a background job)."""
    table: MorphTable = {}
    pairs = morph_pairs(playback)
    for done, (view, a, b) in enumerate(pairs):
        sprites = {s.snapshot_id: s.rgba for s in sets[view].sprites}
        morph = Morph(sprites[a], sprites[b])
        for k in range(1, MORPH_STEPS):
            table[(view, a, b, k)] = morph.at(k / MORPH_STEPS)
        if progress is not None:
            progress(done + 1, len(pairs))
    return table


class FrameImages:
    """QImages of sprites and in-betweens for the sprite sets shown."""

    def __init__(self, sets: Mapping[str, SpriteSet]) -> None:
        self.sets = dict(sets)
        self.morphs: MorphTable = {}
        self._rgba = {
            (view, s.snapshot_id): s.rgba for view, sset in sets.items() for s in sset.sprites
        }
        self._sprites: dict[tuple[object, ...], QImage] = {}
        self._blends: OrderedDict[tuple[object, ...], QImage] = OrderedDict()

    def frame(self, frame: ViewFrame, inbetween: str) -> QImage:
        """The image of one view's frame, blended toward the next one as asked."""
        view, a, b = frame.view, frame.snapshot_id, frame.next_snapshot_id
        if inbetween == "none" or a == b or frame.blend <= 0:
            return self._sprite(view, a)
        if inbetween == "morph" and self.morphs:
            k = round(frame.blend * MORPH_STEPS)
            if k <= 0:
                return self._sprite(view, a)
            if k >= MORPH_STEPS:
                return self._sprite(view, b)
            rgba = self.morphs.get((view, a, b, k))
            if rgba is None:
                rgba = self.morphs.get((view, b, a, MORPH_STEPS - k))
            if rgba is not None:
                return self._blend(("morph", view, a, b, k), lambda: rgba)
        k = round(frame.blend * DISSOLVE_STEPS)
        if k <= 0 or k >= DISSOLVE_STEPS:
            return self._sprite(view, a if k <= 0 else b)
        pa, pb = self._rgba[(view, a)], self._rgba[(view, b)]
        return self._blend(
            ("dissolve", view, a, b, k), lambda: cross_dissolve(pa, pb, k / DISSOLVE_STEPS)
        )

    def _sprite(self, view: str, snapshot_id: str) -> QImage:
        image = self._sprites.get((view, snapshot_id))
        if image is None:
            image = to_qimage(self._rgba[(view, snapshot_id)])
            self._sprites[(view, snapshot_id)] = image
        return image

    def _blend(self, key: tuple[object, ...], make: Callable[[], np.ndarray]) -> QImage:
        """An in-between image, from a small least-recently-used cache."""
        image = self._blends.get(key)
        if image is None:
            image = to_qimage(make())
            self._blends[key] = image
            if len(self._blends) > BLEND_CACHE:
                self._blends.popitem(last=False)
        else:
            self._blends.move_to_end(key)
        return image

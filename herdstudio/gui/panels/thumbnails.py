"""Snapshot thumbnails shared by the panels: the cut-out animal, or its silhouette.

A thumbnail is made from the view's *thumbnail photo*: the photo read at a reduced size
(``SOURCE_PIXELS``, JPEG's DCT scaling), or the full photo a panel has already loaded in
the background and handed over (``remember_photo``). In the window, ``load_in_background``
reads the thumbnail photos in a job when a project opens; until one arrives, a thumbnail
is the snapshot's silhouette, and ``feed().ready`` tells the panels to ask again, so the
GUI thread never decodes a photo (a widget used on its own, outside the window, reads
the reduced photo itself). Each thumbnail is remembered against the exact ``Snapshot``
value it was made from: snapshots are immutable, so a new value (a re-cut, a flip) is a
new thumbnail and nothing else is.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable

import cv2
import numpy as np
from PySide6.QtCore import QObject, Qt, Signal
from PySide6.QtGui import QPixmap

from herdstudio.core.errors import HerdstudioError
from herdstudio.core.project.model import Project, Snapshot
from herdstudio.gui.imaging import cutout_rgba, to_qpixmap

log = logging.getLogger(__name__)

SILHOUETTE_RGB = (70, 90, 120)
"""The colour of a snapshot drawn without its photo (photo missing, unreadable or not read yet)."""
SOURCE_PIXELS = 2_000_000
"""Thumbnail photos are read reduced to at most this many pixels (a 24 MP photo at 1/4)."""
JOB = "thumbnail photos"

Key = tuple[str, int]
Source = tuple[np.ndarray, float]
"""A thumbnail photo and its pixels per project (photo) pixel."""

_PHOTOS: dict[Key, np.ndarray | None] = {}
_SOURCES: dict[Key, Source | None] = {}
_PROMISED: set[Key] = set()
_LOADING: set[Key] = set()
_WINDOW: set[Key] = set()
"""Photos of a project the window opened (``load_in_background``): read off the GUI thread."""
_KEEP = 2


class PhotoFeed(QObject):
    """``ready()``: a thumbnail photo arrived; silhouettes given out can now be replaced."""

    ready = Signal()


_FEED: PhotoFeed | None = None


def feed() -> PhotoFeed:
    """The one ``PhotoFeed`` of the application."""
    global _FEED
    if _FEED is None:
        _FEED = PhotoFeed()
    return _FEED


_PATHS: dict[tuple[int, str], tuple[object, str]] = {}


def _key(project: Project, view_id: str) -> Key | None:
    view = project.views.get(view_id)
    if view is None:
        return None
    memo = (id(view), str(project.folder))  # views are frozen: one path per value and folder
    if _PATHS.get(memo, (None,))[0] is not view:
        if len(_PATHS) > 64:
            _PATHS.clear()
        _PATHS[memo] = (view, str(project.image_path(view_id)))
    path = _PATHS[memo][1]
    try:
        return path, os.stat(path).st_mtime_ns
    except OSError:
        return None


def _keep(table: dict, key: Key, value: object) -> None:
    table.pop(key, None)
    table[key] = value
    while len(table) > _KEEP:
        del table[next(iter(table))]


def remember_photo(project: Project, view_id: str, photo: np.ndarray) -> None:
    """Hand over a view's photo loaded elsewhere (as ``load_image`` gives it)."""
    key = _key(project, view_id)
    if key is not None:
        _keep(_PHOTOS, key, photo)
        _LOADING.discard(key)
        if _SOURCES.get(key) is None:
            _PROMISED.discard(key)
        feed().ready.emit()  # also for a panel that shows the photo itself (the fit page)


def cached_photo(project: Project, view_id: str) -> np.ndarray | None:
    """The view's full photo if it was loaded already (never reads it)."""
    key = _key(project, view_id)
    return _PHOTOS.get(key) if key is not None else None


def expect_photo(project: Project, view_id: str) -> None:
    """A panel is reading the view's full photo in the background (``remember_photo``
    follows): until then ``photo_expected`` says so, and nobody reads it again."""
    key = _key(project, view_id)
    _LOADING.clear()  # one at a time: a read given up (another view chosen) is forgotten
    if key is not None and key not in _PHOTOS:
        _LOADING.add(key)


def photo_expected(project: Project, view_id: str) -> bool:
    """Whether the view's full photo is being read in the background (``expect_photo``)."""
    return _key(project, view_id) in _LOADING


def load_photo_in_background(runner: object, project: Project, view_id: str) -> bool:
    """Read the view's full photo in the ``runner`` (a ``JobRunner``) unless it is known or
    being read; whether it is still to come (``feed().ready`` fires when it arrives).

    Only for a project the window opened (``load_in_background``): a widget used on its
    own reads the photo itself (``view_photo``), as its thumbnails do.
    """
    key = _key(project, view_id)
    if key is None or key in _PHOTOS or key not in _WINDOW:
        return False
    if key in _LOADING:
        return True
    _LOADING.add(key)

    def done(photo: np.ndarray | None) -> None:
        _keep(_PHOTOS, key, photo)
        _LOADING.discard(key)
        feed().ready.emit()

    job = runner.run(f"photo {key[0]}", lambda _progress: _load_or_none(key[0]), done)  # type: ignore[attr-defined]
    for signal in (job.signals.cancelled, job.signals.failed):
        signal.connect(lambda *_: _LOADING.discard(key))
    return True


def _load_or_none(path: str) -> np.ndarray | None:
    from herdstudio.core.project.disk.imageio import load_image

    try:
        return load_image(path)
    except (HerdstudioError, OSError) as error:
        log.warning("thumbnails: cannot read %s: %s", path, error)
        return None


def view_photo(project: Project, view_id: str) -> np.ndarray | None:
    """The view's photo as an RGB(A) array (read now if need be), or None if unreadable."""
    key = _key(project, view_id)
    if key is None:
        return None
    if key not in _PHOTOS:
        _keep(_PHOTOS, key, _load_or_none(key[0]))
    return _PHOTOS[key]


def read_source(path: str) -> Source:
    """The thumbnail photo of ``path`` (any thread): reduced, with its scale."""
    from herdstudio.core.project.disk.imageio import image_info, load_image_with_info

    full = image_info(path)
    photo, info = load_image_with_info(path, max_pixels=SOURCE_PIXELS)
    return photo, info.width / full.width


def _read_or_none(path: str) -> Source | None:
    try:
        return read_source(path)
    except (HerdstudioError, OSError) as error:
        log.warning("thumbnails: cannot read %s: %s", path, error)
        return None


def load_in_background(runner: object, project: Project) -> None:
    """Read the views' thumbnail photos in the ``runner`` (a ``JobRunner``); until they
    arrive, thumbnails are silhouettes, then ``feed().ready`` fires."""
    keys = [k for k in (_key(project, v) for v in project.views) if k is not None]
    _WINDOW.update(keys)
    keys = [k for k in keys if k not in _SOURCES and _PHOTOS.get(k) is None]
    if not keys:
        return
    _PROMISED.update(keys)

    def work(progress: Callable[[int, int], None]) -> list[tuple[Key, Source | None]]:
        read = []
        for k, key in enumerate(keys):
            read.append((key, _read_or_none(key[0])))
            progress(k + 1, len(keys))
        return read

    def done(read: list[tuple[Key, Source | None]]) -> None:
        for key, source in read:
            _keep(_SOURCES, key, source)
            _PROMISED.discard(key)
        feed().ready.emit()

    job = runner.run(JOB, work, done)  # type: ignore[attr-defined]
    job.signals.cancelled.connect(lambda: _PROMISED.difference_update(keys))


def _source(project: Project, view_id: str) -> Source | None | bool:
    """The view's thumbnail photo; False while a background read is under way."""
    key = _key(project, view_id)
    if key is None:
        return None
    if _SOURCES.get(key) is not None:
        return _SOURCES[key]
    photo = _PHOTOS.get(key)
    if photo is not None:
        return photo, 1.0
    if key in _PROMISED:
        return False
    if key not in _SOURCES:  # a widget outside the window: nobody reads it in the background
        _keep(_SOURCES, key, _read_or_none(key[0]))
    return _SOURCES[key]


def _reduced(snapshot: Snapshot, source: Source | None, side: int) -> np.ndarray:
    """The snapshot as RGBA at most ``side`` px (0: as big as the source has it)."""
    x, y, w, h = snapshot.bbox
    scale = 1.0 if source is None else source[1]
    if side and max(w, h) * scale > side:
        scale = side / max(w, h)
    size = (max(1, round(w * scale)), max(1, round(h * scale)))
    mask = snapshot.mask
    if size != (w, h):
        mask = cv2.resize(mask.astype(np.uint8) * 255, size, interpolation=cv2.INTER_AREA) > 127
    if source is None:
        rgba = np.zeros((size[1], size[0], 4), np.uint8)
        rgba[mask] = (*SILHOUETTE_RGB, 255)
        return rgba
    photo, at = source
    x0, y0 = round(x * at), round(y * at)
    x1, y1 = max(x0 + 1, round((x + w) * at)), max(y0 + 1, round((y + h) * at))
    crop = np.zeros((y1 - y0, x1 - x0, photo.shape[2]), np.uint8)
    part = photo[y0:y1, x0:x1]
    crop[: part.shape[0], : part.shape[1]] = part
    if crop.shape[1::-1] != size:
        crop = cv2.resize(crop, size, interpolation=cv2.INTER_AREA)
    return cutout_rgba(crop, mask, (0, 0, *size))


def snapshot_rgba(project: Project, snapshot: Snapshot, *, side: int = 0) -> np.ndarray:
    """The animal as an RGBA array as the method sees it (mirrored when flipped), reduced
    so its longer side is at most ``side`` pixels from the thumbnail photo (0: full size,
    from the full photo)."""
    if side:
        source = _source(project, snapshot.view)
        rgba = _reduced(snapshot, source or None, side)
    else:
        photo = view_photo(project, snapshot.view)
        if photo is None:
            rgba = _reduced(snapshot, None, 0)
        else:
            rgba = cutout_rgba(photo, snapshot.mask, snapshot.bbox)
    return rgba[:, ::-1] if snapshot.flipped else rgba


def _same_picture(a: Snapshot, b: Snapshot) -> bool:
    """Whether two snapshot values draw the same thumbnail (a step that replaces a snapshot
    by an equal copy, like the heading's, keeps its mask array)."""
    return a is b or (
        a.mask is b.mask and a.bbox == b.bbox and a.flipped == b.flipped and a.view == b.view
    )


class Thumbnails:
    """Square thumbnails of ``size`` pixels, cached per snapshot value.

    ``pending`` says whether a silhouette was given out while the thumbnail photo was
    still being read (``feed().ready`` then says when to ask again).
    """

    def __init__(self, size: int = 64) -> None:
        self.size = size
        self._cache: dict[str, tuple[Snapshot, QPixmap, bool]] = {}

    @property
    def pending(self) -> bool:
        return any(not final for _, _, final in self._cache.values())

    def is_final(self, snapshot_id: str) -> bool:
        """Whether the cached thumbnail of ``snapshot_id`` shows its photo (or never will)."""
        cached = self._cache.get(snapshot_id)
        return cached is not None and cached[2]

    def get(self, project: Project, snapshot_id: str) -> QPixmap:
        """The thumbnail of one snapshot (an empty pixmap for an unknown id)."""
        snapshot = project.snapshots.get(snapshot_id)
        if snapshot is None:
            return QPixmap()
        cached = self._cache.get(snapshot_id)
        source = _source(project, snapshot.view)
        fresh = cached is not None and _same_picture(cached[0], snapshot)
        if fresh and (cached[2] or source is False):
            self._cache[snapshot_id] = (snapshot, *cached[1:])
            return cached[1]
        rgba = _reduced(snapshot, source or None, 2 * self.size)
        if snapshot.flipped:
            rgba = rgba[:, ::-1]
        pixmap = to_qpixmap(rgba).scaled(
            self.size,
            self.size,
            Qt.AspectRatioMode.KeepAspectRatio,
            Qt.TransformationMode.SmoothTransformation,
        )
        self._cache[snapshot_id] = (snapshot, pixmap, source is not False)
        return pixmap

"""Snapshot thumbnails shared by the panels: the cut-out animal, or its silhouette.

Photos are read once (a small cache keyed by path and modification time; a panel that
has already loaded a photo in the background hands it over with ``remember_photo``, so a
thumbnail never loads a 24 MP photo on the GUI thread) and each thumbnail is remembered
against the exact ``Snapshot`` value it was made from: snapshots are immutable, so a new
value (a re-cut, a flip) is a new thumbnail and nothing else is. A thumbnail is reduced
before it is composed, so its cost does not grow with the photo.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtGui import QPixmap

from herdstudio.core.errors import HerdstudioError
from herdstudio.core.project.model import Project, Snapshot
from herdstudio.gui.imaging import cutout_rgba, to_qpixmap

log = logging.getLogger(__name__)

SILHOUETTE_RGB = (70, 90, 120)
"""The colour of a snapshot drawn without its photo (photo missing or unreadable)."""


_PHOTOS: dict[tuple[str, int], np.ndarray | None] = {}
_KEEP = 2


def _key(project: Project, view_id: str) -> tuple[str, int] | None:
    if view_id not in project.views:
        return None
    path = Path(project.image_path(view_id))
    try:
        return str(path), path.stat().st_mtime_ns
    except OSError:
        return None


def _keep(key: tuple[str, int], photo: np.ndarray | None) -> None:
    _PHOTOS.pop(key, None)
    _PHOTOS[key] = photo
    while len(_PHOTOS) > _KEEP:
        del _PHOTOS[next(iter(_PHOTOS))]


def remember_photo(project: Project, view_id: str, photo: np.ndarray) -> None:
    """Hand over a view's photo loaded elsewhere (as ``load_image`` gives it)."""
    key = _key(project, view_id)
    if key is not None:
        _keep(key, photo)


def view_photo(project: Project, view_id: str) -> np.ndarray | None:
    """The view's photo as an RGB(A) array, or None if it cannot be read."""
    from herdstudio.core.project.disk.imageio import load_image

    key = _key(project, view_id)
    if key is None:
        return None
    if key not in _PHOTOS:
        try:
            _keep(key, load_image(key[0]))
        except (HerdstudioError, OSError) as error:
            log.warning("thumbnails: cannot read %s: %s", key[0], error)
            _keep(key, None)
    return _PHOTOS[key]


def snapshot_rgba(project: Project, snapshot: Snapshot, *, side: int = 0) -> np.ndarray:
    """The animal as an RGBA array as the method sees it (mirrored when flipped), reduced
    so its longer side is at most ``side`` pixels (0: full size)."""
    photo = view_photo(project, snapshot.view)
    x, y, w, h = snapshot.bbox
    if side and max(w, h) > side and photo is not None:
        import cv2

        scale = side / max(w, h)
        size = (max(1, round(w * scale)), max(1, round(h * scale)))
        crop = cv2.resize(
            np.ascontiguousarray(photo[y : y + h, x : x + w]), size, interpolation=cv2.INTER_AREA
        )
        mask = (
            cv2.resize(snapshot.mask.astype(np.uint8) * 255, size, interpolation=cv2.INTER_AREA)
            > 127
        )
        rgba = cutout_rgba(crop, mask, (0, 0, *size))
    elif photo is not None:
        rgba = cutout_rgba(photo, snapshot.mask, snapshot.bbox)
    else:
        rgba = np.zeros((*snapshot.mask.shape, 4), np.uint8)
        rgba[snapshot.mask] = (*SILHOUETTE_RGB, 255)
    return rgba[:, ::-1] if snapshot.flipped else rgba


class Thumbnails:
    """Square thumbnails of ``size`` pixels, cached per snapshot value."""

    def __init__(self, size: int = 64) -> None:
        self.size = size
        self._cache: dict[str, tuple[Snapshot, QPixmap]] = {}

    def get(self, project: Project, snapshot_id: str) -> QPixmap:
        """The thumbnail of one snapshot (an empty pixmap for an unknown id)."""
        snapshot = project.snapshots.get(snapshot_id)
        if snapshot is None:
            return QPixmap()
        cached = self._cache.get(snapshot_id)
        if cached is not None and cached[0] is snapshot:
            return cached[1]
        rgba = snapshot_rgba(project, snapshot, side=2 * self.size)
        pixmap = to_qpixmap(rgba).scaled(
            self.size,
            self.size,
            Qt.AspectRatioMode.KeepAspectRatio,
            Qt.TransformationMode.SmoothTransformation,
        )
        self._cache[snapshot_id] = (snapshot, pixmap)
        return pixmap

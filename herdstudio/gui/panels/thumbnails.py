"""Snapshot thumbnails shared by the panels: the cut-out animal, or its silhouette.

Photos are read once (a small cache keyed by path and modification time) and each
thumbnail is remembered against the exact ``Snapshot`` value it was made from: snapshots
are immutable, so a new value (a re-cut, a flip) is a new thumbnail and nothing else is.
"""

from __future__ import annotations

import functools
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


@functools.lru_cache(maxsize=2)
def _photo(path: str, mtime_ns: int) -> np.ndarray | None:
    from herdstudio.core.project.imageio import load_image

    try:
        return load_image(path)
    except (HerdstudioError, OSError) as error:
        log.warning("thumbnails: cannot read %s: %s", path, error)
        return None


def view_photo(project: Project, view_id: str) -> np.ndarray | None:
    """The view's photo as an RGB(A) array, or None if it cannot be read."""
    if view_id not in project.views:
        return None
    path = Path(project.image_path(view_id))
    try:
        mtime = path.stat().st_mtime_ns
    except OSError:
        return None
    return _photo(str(path), mtime)


def snapshot_rgba(project: Project, snapshot: Snapshot) -> np.ndarray:
    """The animal as an RGBA array as the method sees it (mirrored when flipped)."""
    photo = view_photo(project, snapshot.view)
    if photo is not None:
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
        pixmap = to_qpixmap(snapshot_rgba(project, snapshot)).scaled(
            self.size,
            self.size,
            Qt.AspectRatioMode.KeepAspectRatio,
            Qt.TransformationMode.SmoothTransformation,
        )
        self._cache[snapshot_id] = (snapshot, pixmap)
        return pixmap

"""The playback panel's sprites kept on disk, so opening a project does not rebuild them.

Building a view's sprites from a 24 MP photo takes many seconds; their fingerprint
(``sprites_inputs``: the photo's path and date, the masks, fits, cycle and parameters)
says exactly what they were built from. ``SpriteCache`` stores each set in the user's
cache folder (``HERDSTUDIO_CACHE_DIR``, else the platform's cache location, ``sprites/``)
under a name made from that fingerprint, so it is found again only while nothing it was
built from has changed, and the project folder is never written to. It is a cache: a
missing or unreadable file just means the sprites are built again, a failed write is
ignored, and only the ``KEEP`` newest files are kept.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import uuid
import zipfile
from pathlib import Path

import numpy as np
from PySide6.QtCore import QStandardPaths

from herdstudio.core.animate.sprite_set import Sprite, SpriteSet, sprites_inputs
from herdstudio.core.animate.sprites import build_sprites
from herdstudio.core.project.model import Project

log = logging.getLogger(__name__)
CACHE_ENV = "HERDSTUDIO_CACHE_DIR"
KEEP = 48
"""Sprite sets kept (the least recently written beyond this are removed)."""


def cache_root() -> Path:
    """The folder of the kept sprites: ``HERDSTUDIO_CACHE_DIR``, else the user's cache."""
    path = os.environ.get(CACHE_ENV)
    if path:
        return Path(path) / "sprites"
    base = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.GenericCacheLocation)
    return Path(base or Path.home() / ".cache") / "herdstudio" / "sprites"


class SpriteCache:
    """Sprite sets by fingerprint, in ``folder`` (default: ``cache_root()``)."""

    def __init__(self, folder: Path | None = None) -> None:
        self.folder = Path(folder) if folder is not None else cache_root()

    def path(self, inputs: str) -> Path:
        return self.folder / f"{hashlib.sha1(inputs.encode()).hexdigest()[:24]}.npz"

    def load(self, view: str, inputs: str) -> SpriteSet | None:
        """The kept set of ``view`` built from ``inputs``, else None."""
        path = self.path(inputs)
        if not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as data:
                header = json.loads(str(data["header"]))
                if header["inputs"] != inputs or header["view"] != view:
                    return None
                frames = data["frames"]
            return _from_header(header, frames)
        except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as error:
            log.info("sprite cache %s not used: %s", path, error)
            return None

    def kept_or_built(self, project: Project, view: str, max_side: int) -> SpriteSet:
        """The view's sprites from the cache while still current, else built (and kept)."""
        kept = self.load(view, sprites_inputs(project, view, max_side=max_side))
        if kept is not None:
            return kept
        built = build_sprites(project, view, max_side=max_side)
        self.save(built)
        return built

    def save(self, sprite_set: SpriteSet) -> None:
        """Keep ``sprite_set`` (written atomically; errors only logged)."""
        if not sprite_set.sprites:
            return
        path = self.path(sprite_set.inputs)
        temp = path.with_name(f".{path.stem}-{uuid.uuid4().hex[:8]}.npz")
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            frames = np.stack([s.rgba for s in sprite_set.sprites])
            header = json.dumps(_header(sprite_set))
            with open(temp, "wb") as file:
                np.savez(file, frames=frames, header=np.array(header))
            os.replace(temp, path)
            self._prune()
        except (OSError, ValueError) as error:
            log.info("sprite cache %s not written: %s", path, error)
            temp.unlink(missing_ok=True)

    def _prune(self) -> None:
        """Remove the oldest sets beyond ``KEEP``."""
        kept = sorted(self.folder.glob("*.npz"), key=lambda p: p.stat().st_mtime, reverse=True)
        for old in kept[KEEP:]:
            old.unlink(missing_ok=True)


def _header(sprite_set: SpriteSet) -> dict[str, object]:
    return {
        "view": sprite_set.view,
        "kind": sprite_set.kind,
        "anchor_xy": list(sprite_set.anchor_xy),
        "scale": sprite_set.scale,
        "anchor_source": sprite_set.anchor_source,
        "source": sprite_set.source,
        "inputs": sprite_set.inputs,
        "doubtful": dict(sprite_set.doubtful),
        "sprites": [[s.snapshot_id, s.between, s.transform] for s in sprite_set.sprites],
    }


def _from_header(header: dict, frames: np.ndarray) -> SpriteSet:
    sprites = tuple(
        Sprite(
            sid,
            np.ascontiguousarray(frames[k]),
            tuple(between) if between else None,
            tuple(transform) if transform else None,
        )
        for k, (sid, between, transform) in enumerate(header["sprites"])
    )
    return SpriteSet(
        view=header["view"],
        kind=header["kind"],
        sprites=sprites,
        anchor_xy=tuple(header["anchor_xy"]),
        scale=float(header["scale"]),
        anchor_source=header["anchor_source"],
        source=header["source"],
        inputs=header["inputs"],
        doubtful=dict(header["doubtful"]),
    )

"""The playback panel's sprites kept on disk, so opening a project does not rebuild them.

Building a view's sprites from a 24 MP photo takes many seconds; their fingerprint
(``sprites_inputs``) says exactly what they were built from. ``SpriteCache`` stores each
view's set in the project folder (``.herdstudio-cache/sprites-<view>.npz``: the frames
and a JSON header holding the fingerprint), and hands it back only while the
fingerprint still matches. It is a cache: a missing, stale or unreadable file just means
the sprites are built again, and a failed write is ignored.
"""

from __future__ import annotations

import json
import logging
import os
import re
import uuid
import zipfile
from pathlib import Path

import numpy as np

from herdstudio.core.animate.sprites import Sprite, SpriteSet, build_sprites, sprites_inputs
from herdstudio.core.project.model import Project

log = logging.getLogger(__name__)
FOLDER = ".herdstudio-cache"


class SpriteCache:
    """Sprite sets of the project in ``folder`` (None: an unsaved project, no cache)."""

    def __init__(self, folder: Path | None) -> None:
        self.folder = Path(folder) / FOLDER if folder is not None else None

    def path(self, view: str) -> Path | None:
        safe = re.sub(r"[^\w.-]", "_", view)
        return self.folder / f"sprites-{safe}.npz" if self.folder is not None else None

    def load(self, view: str, inputs: str) -> SpriteSet | None:
        """The cached set of ``view`` if it was built from ``inputs``, else None."""
        path = self.path(view)
        if path is None or not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as data:
                header = json.loads(str(data["header"]))
                if header["inputs"] != inputs:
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
        path = self.path(sprite_set.view)
        if path is None or not sprite_set.sprites:
            return
        temp = path.with_name(f".{path.stem}-{uuid.uuid4().hex[:8]}.npz")
        try:
            path.parent.mkdir(exist_ok=True)
            frames = np.stack([s.rgba for s in sprite_set.sprites])
            header = json.dumps(_header(sprite_set))
            with open(temp, "wb") as file:
                np.savez(file, frames=frames, header=np.array(header))
            os.replace(temp, path)
        except (OSError, ValueError) as error:
            log.info("sprite cache %s not written: %s", path, error)
            temp.unlink(missing_ok=True)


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

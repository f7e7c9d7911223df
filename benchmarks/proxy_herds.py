"""Stand-ins for unseen side-on herds: snapshots of one animal in motion pasted in a row.

Issue 19 asks for a spread <= 3%, a worst jump <= 6% and every facing right on photos of
one species walking or running side-on that were not tuned on. Such photos are not in
``../shared/data``; a video of one animal walking side-on (DAVIS 2016) or a Muybridge
sequence holds the same thing: one species, one view, the legs at different phases. A
proxy herd takes ``COUNT`` frames spread over the clip's side-on stretch, scales each to
a body size between ``NEAR`` and ``FAR`` (near animals big, as in a photo), and pastes
them left to right on one ground line, in a seeded shuffled order.

Facings were read off the frames by eye (DAVIS masks and Muybridge silhouettes), one per
clip: every frame of the stretch used faces that way. ``TUNED`` may be looked at while
changing cues; ``HELD_OUT`` is only measured. The photos for the sprites are the clip's
JPEGs where DAVIS has them (camel, elephant); elsewhere a flat brown animal on a grey
ground (the steadiness measures read only the alpha).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from PIL import Image

REPO = Path(__file__).resolve().parent.parent
DATA = REPO.parent / "shared" / "data"
DAVIS = DATA / "davis-animals"
MUYBRIDGE = DATA / "muybridge"
COUNT = 8  # snapshots per proxy herd
HEIGHT = 140  # body height in pixels of the middle-sized animal
NEAR, FAR = 1.25, 0.8  # body size of the first and the last animal pasted


@dataclass(frozen=True)
class Clip:
    """One proxy herd's source: frames ``first..last`` of a clip, their facing, template."""

    name: str
    source: str  # "davis" or "muybridge-cutout" or "muybridge-plate"
    sequence: str  # DAVIS sequence, or a folder under the source
    first: int
    last: int
    facing: str  # "left" or "right", every frame
    template: str
    motion: str


CLIPS = {
    c.name: c
    for c in (
        Clip("davis-bear", "davis", "bear", 0, 81, "left", "quadruped", "walking"),
        Clip("muybridge-cutout", "muybridge-cutout", "", 1, 13, "right", "horse", "galloping"),
        Clip("davis-camel", "davis", "camel", 0, 44, "right", "quadruped", "walking"),
        Clip("davis-elephant", "davis", "elephant", 0, 30, "right", "elephant", "walking"),
        Clip("davis-horsejump", "davis", "horsejump-high", 0, 20, "right", "horse", "cantering"),
        Clip("muybridge-plate", "muybridge-plate", "", 1, 12, "right", "horse", "galloping"),
    )
}
TUNED = ("davis-bear", "muybridge-cutout")
HELD_OUT = ("davis-camel", "davis-elephant", "davis-horsejump", "muybridge-plate")


def frames(clip: Clip) -> list[tuple[str, np.ndarray, np.ndarray | None]]:
    """(frame id, bool mask, RGB photo or None) of every frame of the clip's stretch."""
    out = []
    for k in range(clip.first, clip.last + 1):
        if clip.source == "davis":
            mask_path = DAVIS / "Annotations" / "480p" / clip.sequence / f"{k:05d}.png"
            mask = np.asarray(Image.open(mask_path).convert("L")) > 127
            jpeg = DAVIS / "JPEGImages" / "480p" / clip.sequence / f"{k:05d}.jpg"
            photo = np.asarray(Image.open(jpeg).convert("RGB")) if jpeg.exists() else None
        elif clip.source == "muybridge-cutout":
            image = Image.open(MUYBRIDGE / "gallop-horse-cutout" / f"horse_{k:02d}.png")
            mask, photo = np.asarray(image.convert("LA"))[..., 1] > 127, None
        else:
            folder = REPO / "examples" / "muybridge-gallop" / "masks"
            path = next(folder.glob(f"f{k:02d}-*.png"))
            mask, photo = np.asarray(Image.open(path).convert("L")) > 127, None
        out.append((f"{clip.sequence or clip.source}-{k:02d}", mask, photo))
    return out


def pick(clip: Clip, seed: int = 0) -> list[tuple[str, np.ndarray, np.ndarray | None]]:
    """``COUNT`` frames spread evenly over the stretch (a seeded start), shuffled."""
    every = frames(clip)
    rng = np.random.default_rng(seed)
    step = len(every) / COUNT
    start = rng.random() * step
    chosen = [every[int(start + i * step)] for i in range(COUNT)]
    return [chosen[i] for i in rng.permutation(COUNT)]


def herd_photo(
    clip: Clip, folder: Path, *, seed: int = 0, mirror: bool = False
) -> tuple[Path, list[tuple[str, np.ndarray]], dict[str, str]]:
    """The proxy herd as a photo on disk, each animal's photo-sized mask, each one's facing.

    With ``mirror`` each animal is mirrored with probability 1/2 (seeded), so the herd
    holds both facings, as the Weizmann check of ``bench_facing`` does.
    """
    rng = np.random.default_rng(1000 + seed)
    sizes = np.geomspace(NEAR, FAR, COUNT)
    tiles, truth = [], {}
    pad = 6  # ground around every animal: none touches the photo's edge
    for size, (fid, mask, photo) in zip(sizes, pick(clip, seed), strict=True):
        mask = np.pad(mask, pad)
        if photo is not None:
            photo = np.pad(photo, ((pad, pad), (pad, pad), (0, 0)), mode="edge")
        ys, xs = np.nonzero(mask)
        rows = slice(ys.min() - pad, ys.max() + 1 + pad)
        cols = slice(xs.min() - pad, xs.max() + 1 + pad)
        crop = mask[rows, cols]
        factor = size * HEIGHT / (ys.max() + 1 - ys.min())
        shape = (round(crop.shape[1] * factor), round(crop.shape[0] * factor))
        small = cv2.resize(crop.astype(np.float32), shape, interpolation=cv2.INTER_AREA) > 0.5
        if photo is not None:
            rgb = cv2.resize(photo[rows, cols], shape, interpolation=cv2.INTER_AREA)
        else:
            rgb = np.where(small[..., None], (118, 92, 66), (196, 196, 186)).astype(np.uint8)
        flipped = mirror and bool(rng.random() < 0.5)
        if flipped:
            small, rgb = small[:, ::-1], rgb[:, ::-1]
        other = "left" if clip.facing == "right" else "right"
        truth[fid] = other if flipped else clip.facing
        tiles.append((fid, small, rgb))
    return _paste(tiles, folder / f"{clip.name}-{seed}{'-m' if mirror else ''}.png"), truth


def _paste(tiles, path: Path) -> tuple[Path, list[tuple[str, np.ndarray]]]:
    """The tiles side by side, feet on one ground line, saved at ``path``."""
    height = max(t[1].shape[0] for t in tiles)
    width = sum(t[1].shape[1] for t in tiles)
    canvas = np.empty((height, width, 3), np.uint8)
    canvas[:] = (196, 196, 186)
    masks, x = [], 0
    for fid, small, rgb in tiles:
        h, w = small.shape
        canvas[height - h :, x : x + w] = rgb
        full = np.zeros((height, width), bool)
        full[height - h :, x : x + w] = small
        masks.append((fid, full))
        x += w
    cv2.imwrite(str(path), canvas[..., ::-1])
    return path, masks


def proxy_project(name: str, folder: Path, *, seed: int = 0, mirror: bool = False):
    """(project, {snapshot id: frame id}, {snapshot id: facing}) of one proxy herd, one
    snapshot per animal (``a01``… left to right), with the tree's defaults."""
    from herdstudio.core.project.model import Project, Snapshot, View

    clip = CLIPS[name]
    (photo, masks), truth = herd_photo(clip, folder, seed=seed, mirror=mirror)
    project = Project()
    project.views["side"] = View("side", str(photo), "side", clip.template)
    names, facings = {}, {}
    for i, (fid, mask) in enumerate(masks):
        ys, xs = np.nonzero(mask)
        x0, y0, x1, y1 = int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1
        sid = f"a{i + 1:02d}"
        project.snapshots[sid] = Snapshot(
            sid, "side", mask[y0:y1, x0:x1], (x0, y0, x1 - x0, y1 - y0)
        )
        names[sid], facings[sid] = fid, truth[fid]
    return project, names, facings

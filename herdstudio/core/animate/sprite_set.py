"""The sprite values of a view, what they are built from, and a fit's place on them.

``Sprite`` is one frame on the view's common canvas and ``SpriteSet`` a view's frames in
cycle order with the canvas's anchor and scale; ``view_order`` says which frames a view
has, ``sprites_inputs`` fingerprints what a build would use (so a cache knows when sprites
are stale without building them), and ``canvas_placement`` maps a fit onto a sprite for
the skeleton overlay. Kept apart from ``sprites``, which builds them, because the
exporters, the pipeline and the GUI need these values and checks without the build.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from herdstudio.core.animate.alignment import fit_root
from herdstudio.core.project.model import CycleKind, Fit, Project, fingerprint, mask_digest

AnchorMode = Literal["auto", "body", "fit", "ground"]


@dataclass(frozen=True, slots=True, eq=False)
class Sprite:
    """One frame on the view's common canvas.

    Attributes
    ----------
    snapshot_id : str
        The snapshot shown; an in-between's names no snapshot.
    rgba : (H, W, 4) uint8 ndarray
    between : (str, str, float) or None
        ``(from_id, to_id, t)`` for an in-between made by ``morph``.
    transform : (float, float, float, bool) or None
        ``(scale, tx, ty, mirrored)`` mapping photo pixels onto the canvas: canvas x =
        ``tx + s * x`` (``s`` negative when mirrored) and y = ``ty + scale * y``, in edge
        coordinates; None for in-betweens.
    """

    snapshot_id: str
    rgba: np.ndarray
    between: tuple[str, str, float] | None = None
    transform: tuple[float, float, float, bool] | None = None


@dataclass(frozen=True, slots=True, eq=False)
class SpriteSet:
    """The sprites of one view, in cycle order, on one canvas with one anchor.

    Attributes
    ----------
    view : str
    kind : {"full", "half"}
        The cycle's kind.
    sprites : tuple of Sprite
    anchor_xy : (float, float)
        The pivot in canvas pixels from the canvas' top-left corner (where the root or the
        feet are in every frame).
    scale : float
        Canvas pixels per photo pixel for an animal of median size.
    anchor_source : {"body", "fit", "ground"}
    source : {"photo", "silhouette"}
    inputs : str
        The fingerprint of what the set was built from (``sprites_inputs``).
    doubtful : mapping of str to str
        The frames whose alignment is doubtful, and why.
    """

    view: str
    kind: CycleKind
    sprites: tuple[Sprite, ...]
    anchor_xy: tuple[float, float]
    scale: float
    anchor_source: str
    source: str
    inputs: str
    doubtful: Mapping[str, str] = field(default_factory=dict)

    @property
    def size(self) -> tuple[int, int]:
        """Canvas (width, height) in pixels."""
        height, width = self.sprites[0].rgba.shape[:2]
        return width, height

    @property
    def snapshot_ids(self) -> tuple[str, ...]:
        return tuple(sprite.snapshot_id for sprite in self.sprites)


def view_order(project: Project, view_id: str) -> tuple[tuple[str, ...], CycleKind]:
    """The frames of a view: its cycle's order and kind, else its snapshots in project order.

    Parameters
    ----------
    project : Project
    view_id : str

    Returns
    -------
    order : tuple of str
        Snapshot ids (excluded snapshots left out when there is no cycle).
    kind : {"full", "half"}
        ``"full"`` without a cycle.
    """
    cycle = project.cycles.get(view_id)
    if cycle is not None and cycle.order:
        return tuple(cycle.order), cycle.kind
    ids = tuple(s.id for s in project.snapshots_of(view_id, include_excluded=False))
    return ids, "full"


def sprites_inputs(
    project: Project,
    view_id: str,
    *,
    feather: float | None = None,
    match_colors: bool | None = None,
    normalize_size: bool | None = None,
    max_side: int | None = 1024,
    anchor: AnchorMode = "auto",
) -> str:
    """The fingerprint of what ``build_sprites`` would build for this view.

    Parameters
    ----------
    project : Project
    view_id : str
    feather, match_colors, normalize_size, max_side, anchor
        As for ``build_sprites``.

    Returns
    -------
    str
        Changes with the frames, their masks, boxes and fits, the photo file (size and
        modification time) and every option.
    """
    params = project.parameters
    order, kind = view_order(project, view_id)
    photo = project.image_path(view_id)
    stat = photo.stat() if photo.is_file() else None
    snaps = [project.snapshots[sid] for sid in order if sid in project.snapshots]
    return fingerprint(
        "sprites",
        view_id,
        list(order),
        kind,
        str(photo),
        stat and [stat.st_size, stat.st_mtime_ns],
        [[s.id, mask_digest(s.mask), list(s.bbox), s.flipped] for s in snaps],
        [_fit_key(project.fits.get(s.id)) for s in snaps],
        params.feather if feather is None else feather,
        params.match_colors if match_colors is None else match_colors,
        params.normalize_size if normalize_size is None else normalize_size,
        max_side,
        anchor,
    )


def _fit_key(fit: Fit | None) -> object:
    return None if fit is None else [dict(fit.placement), round(float(fit.iou), 6)]


def canvas_placement(sprite: Sprite, fit: Fit) -> tuple[float, float, float, bool] | None:
    """A fit's placement on a sprite's canvas, for the skeleton overlay.

    Parameters
    ----------
    sprite : Sprite
    fit : Fit
        The fit of ``sprite.snapshot_id``.

    Returns
    -------
    (float, float, float, bool) or None
        (tx, ty, scale, flip) in canvas edge coordinates; None for an in-between.
    """
    if sprite.transform is None:
        return None
    scale, tx, ty, mirrored = sprite.transform
    rx, ry = fit_root(fit)  # type: ignore[misc]
    x = tx + (-scale if mirrored else scale) * rx  # canvas edge coordinates, as Qt draws
    y = ty + scale * ry
    flip = bool(fit.placement.get("flip", 0.0)) ^ mirrored
    return x, y, scale * float(fit.placement["scale"]), flip

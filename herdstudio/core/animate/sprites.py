"""Sprites: each snapshot's cut-out on one canvas per view, aligned along the cycle.

A sprite is the RGBA cut-out of the source photo with the snapshot's mask as alpha.
All sprites of a view share one canvas size and one anchor (pivot) point, and every
animal is scaled so that it has the cycle's median size: played in turn, the frames do
not jitter or breathe even though they come from different individuals at different
depths (Xu et al.'s pose consistency).

Anchor (``anchor="auto"``, the same as ``"body"``): the body, not the bounding box
(``alignment.body_anchors``): the fitted root where the fit is good, the silhouette's
trunk (limbs opened away) shifted onto the root where it is not; frames whose
alignment is doubtful are listed with a reason in ``SpriteSet.doubtful``.
``"fit"`` anchors on the fitted root of every frame (the method before body alignment)
and ``"ground"`` on the ground line (the bottom of the mask at its column centroid).

Size: a cycle is one individual's motion, so by default (``normalize_size``, the
project parameter of that name) every animal is scaled to the cycle's median body length
(``"body"`` and ``"ground"``: the square root of the mask's area; ``"fit"``: the fit's
scale): the near animal of a herd is big because it is near.
Off, one scale serves the whole cycle and the photo's relative sizes are kept (a calf
stays a calf). Colours: ``tone.match_cycle_colors``. A view
whose photo file is missing still gets sprites: flat-coloured silhouettes from the
masks (``SpriteSet.source == "silhouette"``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from herdstudio.core.animate.alignment import body_anchors, fit_body_centre, fit_root
from herdstudio.core.animate.canvas import Cut, cut_out, layout, place, size_factors
from herdstudio.core.animate.sprite_set import (
    AnchorMode,
    Sprite,
    SpriteSet,
    sprites_inputs,
    view_order,
)
from herdstudio.core.animate.tone import match_cycle_colors
from herdstudio.core.errors import ExportError, HerdstudioError
from herdstudio.core.pose.posing import skeleton_xy, view_template
from herdstudio.core.project.model import CycleKind, Fit, Progress, Project, Snapshot


def build_sprites(
    project: Project,
    view_id: str,
    *,
    photo: np.ndarray | None = None,
    feather: float | None = None,
    match_colors: bool | None = None,
    normalize_size: bool | None = None,
    max_side: int | None = 1024,
    anchor: AnchorMode = "auto",
    progress: Progress | None = None,
) -> SpriteSet:
    """The sprites of one view in cycle order (see the module docstring).

    ``photo`` overrides loading the view's image; ``feather`` (output pixels),
    ``match_colors`` and ``normalize_size`` default to the project parameters;
    ``max_side`` caps the canvas (larger animals are scaled down, never up). Raises
    ``ExportError`` for a view without frames and ``ImageError`` for a photo that exists
    but cannot be read.

    Parameters
    ----------
    project : Project
        Read only.
    view_id : str
        The view to build.
    photo : (H, W, 3) or (H, W, 4) uint8 ndarray, optional
        The view's photo, instead of loading it.
    feather : float, optional
        The alpha ramp inside the edge, in output pixels.
    match_colors : bool, optional
        Even out the sprites' colours across the cycle.
    normalize_size : bool
        Scale every animal to the median size.
    max_side : int or None
        The canvas's longest side in pixels.
    anchor : {"auto", "fit", "ground"}
        The pivot: the fitted root, or the feet on the ground.
    progress : callable ``(done, total) -> None``, optional
        May raise ``Cancelled``.

    Returns
    -------
    SpriteSet
        One (h, w, 4) uint8 RGBA sprite per frame on a shared canvas, and
        ``anchor_xy`` in canvas pixels from the top-left.

    Raises
    ------
    ExportError
        A view without frames.
    ImageError
        A photo that exists but cannot be read.
    """
    if view_id not in project.views:
        raise ExportError(f"no view {view_id!r} in the project")
    params = project.parameters
    feather = params.feather if feather is None else float(feather)
    match_colors = params.match_colors if match_colors is None else bool(match_colors)
    if normalize_size is None:
        normalize_size = params.normalize_size
    inputs = sprites_inputs(
        project,
        view_id,
        feather=feather,
        match_colors=match_colors,
        normalize_size=normalize_size,
        max_side=max_side,
        anchor=anchor,
    )
    snapshots, kind = _frames(project, view_id)
    if photo is None:
        photo = _load_photo(project.image_path(view_id))
    margin = int(np.ceil(2 * feather)) + 2
    cuts = [cut_out(photo, snap, margin) for snap in snapshots]
    cuts, source, doubtful = _anchored(project, view_id, snapshots, cuts, anchor, margin)
    scales = size_factors(cuts, normalize_size)
    base, canvas, anchor_xy = layout(cuts, scales, pad=margin, max_side=max_side)
    sprites = []
    for i, (snap, cut) in enumerate(zip(snapshots, cuts, strict=True)):
        scale = base * scales[i]
        rgba = place(cut, scale, anchor_xy, canvas, feather)
        sprites.append(Sprite(snap.id, rgba, transform=_transform(snap, cut, scale, anchor_xy)))
        if progress is not None:
            progress(i + 1, len(cuts))
    if match_colors and photo is not None:
        sprites = match_cycle_colors(sprites)
    return SpriteSet(
        view=view_id,
        kind=kind,
        sprites=tuple(sprites),
        anchor_xy=anchor_xy,
        scale=base,
        anchor_source=source,
        source="photo" if photo is not None else "silhouette",
        inputs=inputs,
        doubtful=doubtful,
    )


def _frames(project: Project, view_id: str) -> tuple[list[Snapshot], CycleKind]:
    """The view's snapshots in cycle order and the cycle kind (ExportError if none)."""
    order, kind = view_order(project, view_id)
    missing = [sid for sid in order if sid not in project.snapshots]
    if missing:
        raise ExportError(f"view {view_id!r}: the cycle names unknown snapshots {missing}")
    if not order:
        raise ExportError(f"view {view_id!r} has no snapshots to make sprites from")
    return [project.snapshots[sid] for sid in order], kind


def _anchored(
    project: Project,
    view_id: str,
    snapshots: Sequence[Snapshot],
    cuts: list[Cut],
    anchor: AnchorMode,
    margin: int,
) -> tuple[list[Cut], str, dict[str, str]]:
    """The cuts with their anchor and size set, the anchor source, the doubtful frames."""
    fits = [project.fits.get(s.id) for s in snapshots]
    complete = all(f is not None for f in fits)
    if anchor == "fit" and not complete:
        raise ExportError(f"view {view_id!r}: anchor='fit' needs a fit for every frame")
    if anchor == "ground" or (anchor == "fit" and not complete):
        out = []
        for snap, cut in zip(snapshots, cuts, strict=True):
            ax, ay = ground_anchor(snap.oriented_mask())
            out.append(replace(cut, anchor_xy=(ax + margin, ay + margin), size=_body_size(snap)))
        return out, "ground", {}
    roots = [_oriented_root(s, f) for s, f in zip(snapshots, fits, strict=True)]
    if anchor == "fit":
        out = [
            replace(
                cut,
                anchor_xy=(root[0] + margin, root[1] + margin),
                size=float(fit.placement.get("scale", 0.0)) or float(np.sqrt(snap.mask.sum())),
            )
            for snap, cut, fit, root in zip(snapshots, cuts, fits, roots, strict=True)
        ]
        return out, "fit", {}
    ious = [0.0 if f is None else float(f.iou) for f in fits]
    centres = _fit_centres(project, view_id, snapshots, fits)
    bodies = body_anchors([s.oriented_mask() for s in snapshots], centres, ious)
    out = [
        replace(cut, anchor_xy=(b.anchor[0] + margin, b.anchor[1] + margin), size=_body_size(s))
        for s, cut, b in zip(snapshots, cuts, bodies, strict=True)
    ]
    doubtful = {s.id: b.doubtful for s, b in zip(snapshots, bodies, strict=True) if b.doubtful}
    return out, "body", doubtful


def _body_size(snap: Snapshot) -> float:
    """An animal's size for one body size per cycle: the square root of its mask's area.

    Steadier than the trunk's length, which jumps when a head or a tail joins or leaves
    the opened trunk (bench_real_herds.py: COCO 154, three zebras at three distances,
    outline spread 1.7% against 2.4%, worst jump 4.1% against 6.1%)."""
    return float(np.sqrt(max(int(np.count_nonzero(snap.mask)), 1)))


def _fit_centres(
    project: Project, view_id: str, snapshots: Sequence[Snapshot], fits: Sequence[Fit | None]
) -> list[tuple[float, float] | None]:
    """Each fit's trunk centre (``alignment.fit_body_centre``) on its oriented mask."""
    try:
        template = view_template(project, view_id)
    except HerdstudioError:
        return [None] * len(snapshots)
    out: list[tuple[float, float] | None] = []
    for snap, fit in zip(snapshots, fits, strict=True):
        try:
            cx, cy = fit_body_centre(template, skeleton_xy(project, fit))  # type: ignore[arg-type]
        except (HerdstudioError, AttributeError):  # no fit, or one of another template
            out.append(None)
            continue
        out.append(_oriented_point(snap, (cx + 0.5, cy + 0.5)))
    return out


def _oriented_root(snap: Snapshot, fit: Fit | None) -> tuple[float, float] | None:
    """The fitted root in the snapshot's oriented mask (edge coordinates), or None."""
    root = fit_root(fit)
    return None if root is None else _oriented_point(snap, root)


def _oriented_point(snap: Snapshot, point: tuple[float, float]) -> tuple[float, float]:
    """A photo point (edge coordinates) on the snapshot's oriented mask."""
    root = point
    x, y, w, _ = snap.bbox
    rx, ry = root[0] - x, root[1] - y
    return (w - rx, ry) if snap.flipped else (rx, ry)


def _transform(
    snap: Snapshot, cut: Cut, scale: float, anchor_xy: tuple[float, float]
) -> tuple[float, float, float, bool]:
    """Photo edge coordinates -> canvas: the crop's offset, mirroring and scale folded in."""
    x, y, w, _ = snap.bbox
    crop_w = cut.alpha.shape[1]
    margin = (crop_w - w) / 2.0
    # crop x of photo x: (px - x + margin), mirrored: crop_w - that
    ty = anchor_xy[1] + scale * (margin - y - cut.anchor_xy[1])
    if snap.flipped:
        tx = anchor_xy[0] + scale * (crop_w + x - margin - cut.anchor_xy[0])
        return scale, tx, ty, True
    tx = anchor_xy[0] + scale * (margin - x - cut.anchor_xy[0])
    return scale, tx, ty, False


def _load_photo(path: Path) -> np.ndarray | None:
    """The view's photo, or None when the file is not there (silhouette sprites)."""
    if not path.is_file():
        return None
    from herdstudio.core.project.disk.imageio import load_image

    return load_image(path)


def ground_anchor(mask: np.ndarray) -> tuple[float, float]:
    """The ground contact of a mask: its column centroid at the bottom edge of the mask.

    Parameters
    ----------
    mask : (H, W) bool ndarray

    Returns
    -------
    (float, float)
        In pixels from the mask's top-left corner (the bottom edge of the lowest row); the
        bottom centre for an empty mask.

    Examples
    --------
    >>> mask = np.zeros((4, 6), bool); mask[1:3, 2:4] = True
    >>> ground_anchor(mask)
    (3.0, 3.0)
    """
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        h, w = mask.shape
        return w / 2.0, float(h)
    return float(cols.mean()) + 0.5, float(rows.max()) + 1.0


def build_all_sprites(
    project: Project, *, progress: Progress | None = None, **options: object
) -> dict[str, SpriteSet]:
    """``build_sprites`` for every view that has frames, keyed by view id.

    Parameters
    ----------
    project : Project
        Read only.
    progress : callable ``(done, total) -> None``, optional
        Over all views; may raise ``Cancelled``.
    **options
        Passed to ``build_sprites``.

    Returns
    -------
    dict of str to SpriteSet
    """
    views = [v for v in project.views if view_order(project, v)[0]]
    out = {}
    for i, view_id in enumerate(views):
        out[view_id] = build_sprites(project, view_id, **options)  # type: ignore[arg-type]
        if progress is not None:
            progress(i + 1, len(views))
    return out

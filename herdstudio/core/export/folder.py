"""Export a project's animation in every format at once, replacing an old export safely.

Formats (all by default): ``sheet`` (``sprites.png`` + ``sprites.json``), ``frames``
(``frames/<view>_<NN>.png``), ``gif`` (``preview.gif``), ``apng`` (``preview.apng``),
``player`` (``player.html``), ``poses`` (``poses.json``), ``godot``
(``sprites.tres``) and ``bvh`` (``motion.bvh``, when the cycle frames have fits: see
``bvh``).

Files are written into ``out`` by ``install.install_files``, which replaces an earlier
export safely and never touches files herdstudio did not write (see there). An ``out``
inside the project folder is refused (a save would delete or mix up its files).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from herdstudio.core.animate.inbetweens import with_inbetweens
from herdstudio.core.animate.playback import Inbetween, Playback, PlayMode
from herdstudio.core.animate.sprite_set import SpriteSet
from herdstudio.core.animate.sprites import build_sprites
from herdstudio.core.errors import ExportError
from herdstudio.core.export.bvh import bvh_files, bvh_notes
from herdstudio.core.export.frames import file_stems, frame_files
from herdstudio.core.export.install import MANIFEST, install_files
from herdstudio.core.export.media import (
    encode_apng,
    encode_gif,
    godot_sprite_frames,
    preview_frames,
)
from herdstudio.core.export.player import player_html
from herdstudio.core.export.poses import poses_document
from herdstudio.core.export.readable import readable_sprites
from herdstudio.core.export.sheet import pack_sheet, sheet_json
from herdstudio.core.order.quality import quality_notes
from herdstudio.core.project.disk.atomic import dumps_json, encode_png
from herdstudio.core.project.model import Progress, Project
from herdstudio.core.project.outputs import check_output

FORMATS = ("sheet", "frames", "gif", "apng", "player", "poses", "godot", "bvh")


@dataclass(frozen=True, slots=True)
class ExportResult:
    """What an export wrote and removed, and how long it took.

    Attributes
    ----------
    folder : Path
        The export folder.
    files : tuple of str
        The files written, relative to ``folder``.
    removed : tuple of str
        Files of an earlier export that were removed.
    seconds : float
    views : tuple of str
        The views exported.
    notes : tuple of str
        Lines for the user: the cycle verdicts, and what the BVH holds.
    """

    folder: Path
    files: tuple[str, ...]
    removed: tuple[str, ...]
    seconds: float
    views: tuple[str, ...]
    notes: tuple[str, ...]


def parse_formats(formats: Iterable[str] | str | None) -> tuple[str, ...]:
    """Validated format names, in ``FORMATS`` order (``None`` or ``"all"`` = all).

    Parameters
    ----------
    formats : iterable of str, str or None
        Names, or one string of names separated by commas or spaces.

    Returns
    -------
    tuple of str

    Raises
    ------
    ExportError
        For an unknown name, or none.

    Examples
    --------
    >>> parse_formats("gif, bvh")
    ('gif', 'bvh')
    """
    if formats is None:
        return FORMATS
    if isinstance(formats, str):
        formats = [f for f in formats.replace(",", " ").split() if f]
    chosen = set(formats)
    if "all" in chosen:
        return FORMATS
    unknown = sorted(chosen - set(FORMATS))
    if unknown:
        raise ExportError(f"unknown export format(s) {unknown}; choose from {', '.join(FORMATS)}")
    if not chosen:
        raise ExportError("no export format chosen")
    return tuple(f for f in FORMATS if f in chosen)


def export_project(
    project: Project,
    out: str | os.PathLike[str],
    *,
    formats: Iterable[str] | str | None = FORMATS,
    progress: Progress | None = None,
    sprite_sets: Mapping[str, SpriteSet] | None = None,
    fps: float | None = None,
    speed: float = 1.0,
    mode: PlayMode = "auto",
    inbetween: Inbetween = "none",
    inbetweens: int = 1,
    overwrite: bool = False,
    readable: Mapping[str, object] | None = None,
    match_colors: bool | None = None,
    normalize_size: bool | None = None,
    sheet_columns: int | None = None,
    frame_pattern: str | None = None,
    link_current: bool = False,
) -> ExportResult:
    """Write the chosen formats of the project's animation into the folder ``out``.

    Every view with a cycle is exported, in sync through the project's link. ``fps``
    defaults to the project parameter; ``sprite_sets`` reuses sprites already built.
    ``inbetween`` ("dissolve" or "morph") adds ``inbetweens`` frames per step and
    multiplies the frame rate to match (``export_inbetweens``). ``readable`` holds the
    options of ``readable.readable_sprites`` (scale, resample, min_height, padding, trim);
    ``match_colors`` and ``normalize_size`` override the project's tone matching and
    size normalisation (the sprites are then rebuilt). ``sheet_columns`` lays the sheet
    out as a grid of that many columns instead of packing it (``sheet.pack_sheet``);
    ``frame_pattern`` names the frame files (``frames.frame_paths``). The BVH composes
    the two views only when ``link_current`` (``pipeline.is_current(project, "link")``).
    Raises ``ExportError`` (nothing is changed in ``out``) when there is nothing to
    export or ``out`` cannot be written, lies inside the project folder, or holds files
    herdstudio did not write where it would write (unless ``overwrite``); ``Cancelled``
    from ``progress`` likewise.

    Parameters
    ----------
    project : Project
        Read only; every view with a cycle is exported.
    out : str or os.PathLike
        The folder to write into (created if missing; files of an earlier export that are
        no longer produced are removed).
    formats : iterable of str, str or None
        Names from ``FORMATS`` (or ``"all"``).
    progress : callable ``(done, total) -> None``, optional
        May raise ``Cancelled``.
    sprite_sets : mapping of str to SpriteSet, optional
        Sprites already built, by view id.
    fps : float, optional
        Frames per second (default: the project's).
    speed : float
        Playback speed factor.
    mode : {"auto", "loop", "pingpong"}
        How a cycle plays.
    inbetween : {"none", "dissolve", "morph"}
        Frames added between the cut-outs.
    inbetweens : int
        How many per step.
    overwrite : bool
        Replace files in ``out`` that herdstudio did not write (or that changed since).
    sheet_columns : int, optional
        The sprite sheet as a grid of this many columns (default: packed).
    frame_pattern : str, optional
        The frame files' names, e.g. ``"{view}-{frame:03d}"`` (default ``{view}_{index:02d}``).
    link_current : bool
        Whether the project's link is current: the BVH then holds the composed motion.

    Returns
    -------
    ExportResult
        The files written (relative to ``folder``), those removed, and notes.

    Raises
    ------
    ExportError
        Nothing to export, ``out`` cannot be written, lies inside the project folder or
        holds files herdstudio did not write (unless ``overwrite``); ``out`` is unchanged then.
    Cancelled
        When ``progress`` cancels; ``out`` is unchanged.
    """
    started = time.perf_counter()
    chosen = parse_formats(formats)
    folder = Path(out)
    guard = check_output(folder, project=project, folder=True)
    _check_folder(folder)
    playback = Playback.from_project(project, fps=fps, speed=speed, mode=mode)
    views = playback.views
    steps = len(views) + len(chosen) + 1
    done = 0

    def step() -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, steps)

    rebuild = match_colors is not None or normalize_size is not None
    sets = {} if rebuild else dict(sprite_sets or {})
    for view in views:
        if view not in sets:
            sets[view] = build_sprites(
                project, view, match_colors=match_colors, normalize_size=normalize_size
            )
        step()
    if inbetween != "none":
        sets, playback = with_inbetweens(sets, playback, method=inbetween, count=inbetweens)
    if readable:
        sets = {v: readable_sprites(s, **readable) for v, s in sets.items()}  # type: ignore[arg-type]
    layout = (sheet_columns, frame_pattern)
    files = _render(project, sets, playback, chosen, step, layout, link_current=link_current)
    notes = (
        quality_notes(project, views)
        + tuple(
            f"view {v!r}: no photo found, sprites are silhouettes of the masks"
            for v in views
            if sets[v].source == "silhouette"
        )
        + (bvh_notes(project, link_current=link_current) if "bvh" in chosen else ())
    )
    removed = install_files(folder, files, overwrite=overwrite, protected=guard)
    step()
    return ExportResult(
        folder, tuple(sorted(files)), removed, time.perf_counter() - started, views, notes
    )


def _render(
    project: Project,
    sets: Mapping[str, SpriteSet],
    playback: Playback,
    chosen: tuple[str, ...],
    step: Callable[[], None],
    layout: tuple[int | None, str | None] = (None, None),
    *,
    link_current: bool = False,
) -> dict[str, bytes]:
    """The bytes of every chosen output file, keyed by path relative to the export folder."""
    stems = file_stems(playback.views)
    sheet_columns, frame_pattern = layout  # the sheet's grid columns, the frames' names
    sheet = pack_sheet(sets, playback, columns=sheet_columns)
    sheet_png = encode_png(sheet.image)
    files: dict[str, bytes] = {}
    previews = None
    for fmt in chosen:
        if fmt == "sheet":
            files["sprites.png"] = sheet_png
            files["sprites.json"] = _ordered_json(sheet_json(sheet, sets))
        elif fmt == "frames":
            files.update(frame_files(sets, stems, frame_pattern))
        elif fmt in ("gif", "apng"):
            previews = previews or preview_frames(sets, playback)
            encode = encode_gif if fmt == "gif" else encode_apng
            files[f"preview.{fmt}"] = encode(*previews)
        elif fmt == "player":
            title = _title(project)
            notes = quality_notes(project, playback.views)
            files["player.html"] = player_html(
                sheet_png, sheet, sets, playback, title=title, notes=notes
            ).encode()
        elif fmt == "poses":
            document = poses_document(project, sets, playback, sheet, stems, frame_pattern)
            files["poses.json"] = dumps_json(document).encode("utf-8")
        elif fmt == "godot":
            files["sprites.tres"] = godot_sprite_frames(sheet, playback).encode("utf-8")
            files.setdefault("sprites.png", sheet_png)
        elif fmt == "bvh":
            files.update(bvh_files(project, link_current=link_current))
        step()
    return files


def _ordered_json(document: dict) -> bytes:
    """JSON in insertion order (frames "0", "1", ..., "10" as Aseprite lists them)."""
    return (json.dumps(document, indent=1, ensure_ascii=False, allow_nan=False) + "\n").encode()


def _title(project: Project) -> str:
    name = project.folder.name if project.folder is not None else ""
    name = name.encode("utf-8", "replace").decode("utf-8")  # a folder name not in UTF-8
    return f"{name} — herdstudio" if name else "herdstudio sprite"


def _check_folder(folder: Path) -> None:
    for sub in ("frames",):
        if (folder / sub).exists() and not (folder / sub).is_dir():
            raise ExportError(
                f"cannot export into {folder}: {folder / sub} is a file, not a folder"
            )


__all__ = ["FORMATS", "MANIFEST", "ExportResult", "export_project", "parse_formats"]

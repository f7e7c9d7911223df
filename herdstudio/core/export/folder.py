"""Export a project's animation in every format at once, replacing an old export safely.

Formats (all by default): ``sheet`` (``sprites.png`` + ``sprites.json``), ``frames``
(``frames/<view>_<NN>.png``), ``gif`` (``preview.gif``), ``apng`` (``preview.apng``),
``player`` (``player.html``), ``poses`` (``poses.json``) and ``godot``
(``sprites.tres``).

Safety: every output is first written into a temporary folder inside ``out`` (same file
system), then moved over its target with ``os.replace``, one file at a time, so no file
is ever seen half-written; the old files are kept aside until all are in place, and put
back if any move fails (a crash in the middle of the swap can leave a mix of old and new
complete files, never a partial one). A manifest (``.herdstudio-export.json``, written last) lists
what the export wrote; the next export into the folder removes only files listed there
that it no longer produces (e.g. frames of a cycle that got shorter). Nothing else in
``out`` is ever touched.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from herdstudio import __version__
from herdstudio.core.animate.inbetweens import with_inbetweens
from herdstudio.core.animate.playback import Inbetween, Playback, PlayMode
from herdstudio.core.animate.sprites import SpriteSet, build_sprites
from herdstudio.core.errors import ExportError
from herdstudio.core.export.media import (
    encode_apng,
    encode_gif,
    file_stems,
    frame_files,
    godot_sprite_frames,
    poses_document,
    preview_frames,
    readable_sprites,
)
from herdstudio.core.export.player import player_html
from herdstudio.core.export.sheet import pack_sheet, sheet_json
from herdstudio.core.project.atomic import TEMP_PREFIX, atomic_write_json, dumps_json, encode_png
from herdstudio.core.project.model import Progress, Project

FORMATS = ("sheet", "frames", "gif", "apng", "player", "poses", "godot")
MANIFEST = ".herdstudio-export.json"


@dataclass(frozen=True, slots=True)
class ExportResult:
    """What an export wrote (paths relative to ``folder``) and removed, and how long it took."""

    folder: Path
    files: tuple[str, ...]
    removed: tuple[str, ...]
    seconds: float
    views: tuple[str, ...]
    notes: tuple[str, ...]


def parse_formats(formats: Iterable[str] | str | None) -> tuple[str, ...]:
    """Validated format names, in ``FORMATS`` order (``None`` or ``"all"`` = all)."""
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
    readable: Mapping[str, object] | None = None,
    match_colors: bool | None = None,
    normalize_size: bool | None = None,
) -> ExportResult:
    """Write the chosen formats of the project's animation into the folder ``out``.

    Every view with a cycle is exported, in sync through the project's link. ``fps``
    defaults to the project parameter; ``sprite_sets`` reuses sprites already built.
    ``inbetween`` ("dissolve" or "morph") adds ``inbetweens`` frames per step and
    multiplies the frame rate to match (``export_inbetweens``). ``readable`` holds the
    options of ``media.readable_sprites`` (scale, resample, min_height, padding, trim);
    ``match_colors`` and ``normalize_size`` override the project's tone matching and
    size normalisation (the sprites are then rebuilt).
    Raises ``ExportError`` (nothing is changed in ``out``) when there is nothing to
    export or ``out`` cannot be written; ``Cancelled`` from ``progress`` likewise.
    """
    started = time.perf_counter()
    chosen = parse_formats(formats)
    folder = Path(out)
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
                project, view, match_colors=match_colors, normalize_scale=normalize_size
            )
        step()
    if inbetween != "none":
        sets, playback = with_inbetweens(sets, playback, method=inbetween, count=inbetweens)
    if readable:
        sets = {v: readable_sprites(s, **readable) for v, s in sets.items()}  # type: ignore[arg-type]
    files = _render(project, sets, playback, chosen, step)
    notes = tuple(
        f"view {v!r}: no photo found, sprites are silhouettes of the masks"
        for v in views
        if sets[v].source == "silhouette"
    )
    removed = _install(folder, files)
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
) -> dict[str, bytes]:
    """The bytes of every chosen output file, keyed by path relative to the export folder."""
    stems = file_stems(playback.views)
    sheet = pack_sheet(sets, playback)
    sheet_png = encode_png(sheet.image)
    files: dict[str, bytes] = {}
    previews = None
    for fmt in chosen:
        if fmt == "sheet":
            files["sprites.png"] = sheet_png
            files["sprites.json"] = _ordered_json(sheet_json(sheet, sets))
        elif fmt == "frames":
            files.update(frame_files(sets, stems))
        elif fmt in ("gif", "apng"):
            previews = previews or preview_frames(sets, playback)
            encode = encode_gif if fmt == "gif" else encode_apng
            files[f"preview.{fmt}"] = encode(*previews)
        elif fmt == "player":
            title = _title(project)
            files["player.html"] = player_html(
                sheet_png, sheet, sets, playback, title=title
            ).encode()
        elif fmt == "poses":
            document = poses_document(project, sets, playback, sheet, stems)
            files["poses.json"] = dumps_json(document).encode("utf-8")
        elif fmt == "godot":
            files["sprites.tres"] = godot_sprite_frames(sheet, playback).encode("utf-8")
            files.setdefault("sprites.png", sheet_png)
        step()
    return files


def _ordered_json(document: dict) -> bytes:
    """JSON in insertion order (frames "0", "1", ..., "10" as Aseprite lists them)."""
    return (json.dumps(document, indent=1, ensure_ascii=False, allow_nan=False) + "\n").encode()


def _title(project: Project) -> str:
    name = project.folder.name if project.folder is not None else ""
    return f"{name} — herdstudio" if name else "herdstudio sprite"


def _check_folder(folder: Path) -> None:
    if folder.exists() and not folder.is_dir():
        raise ExportError(f"cannot export into {folder}: it is a file, not a folder")
    for sub in ("frames",):
        if (folder / sub).exists() and not (folder / sub).is_dir():
            raise ExportError(
                f"cannot export into {folder}: {folder / sub} is a file, not a folder"
            )


def _install(folder: Path, files: Mapping[str, bytes]) -> tuple[str, ...]:
    """Write ``files`` into a temporary folder in ``folder``, then swap each into place.

    All or nothing: if any swap fails, the files already swapped are put back.
    """
    try:
        folder.mkdir(parents=True, exist_ok=True)
        temp = Path(tempfile.mkdtemp(prefix=TEMP_PREFIX + "export-", dir=folder))
    except OSError as error:
        raise ExportError(f"cannot create the export folder {folder}: {error.strerror}") from None
    try:
        for rel, data in files.items():
            _write_synced(temp / "new" / rel, data)
        previous = _read_manifest(folder)
        _swap_in(folder, temp, list(files))
        removed = _remove_stale(folder, previous, set(files))
        atomic_write_json(
            folder / MANIFEST,
            {"app": "herdstudio", "version": __version__, "files": sorted(files)},
        )
    except OSError as error:
        raise ExportError(f"cannot write the export into {folder}: {error}") from None
    finally:
        shutil.rmtree(temp, ignore_errors=True)
    return removed


def _swap_in(folder: Path, temp: Path, names: list[str]) -> None:
    """Move each new file over its target, keeping the old one aside to restore on failure."""
    done: list[tuple[Path, Path | None]] = []
    created: list[Path] = []
    try:
        for rel in names:
            target = folder / rel
            if target.is_dir() and not target.is_symlink():
                raise IsADirectoryError(f"{target} is a folder")
            if not target.parent.is_dir():
                target.parent.mkdir(parents=True)
                created.append(target.parent)
            saved = None
            if target.exists() or target.is_symlink():
                saved = temp / "old" / rel
                saved.parent.mkdir(parents=True, exist_ok=True)
                os.replace(target, saved)
            done.append((target, saved))
            os.replace(temp / "new" / rel, target)
    except OSError:
        for target, saved in reversed(done):
            with contextlib.suppress(OSError):
                if saved is not None:
                    os.replace(saved, target)
                else:
                    target.unlink(missing_ok=True)
        for path in reversed(created):
            with contextlib.suppress(OSError):
                path.rmdir()
        raise


def _write_synced(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())


def _read_manifest(folder: Path) -> list[str]:
    """The files a previous export listed (an unreadable manifest lists none)."""
    try:
        data = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
        files = data["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return []
    return [f for f in files if isinstance(f, str)] if isinstance(files, list) else []


def _remove_stale(folder: Path, previous: list[str], current: set[str]) -> tuple[str, ...]:
    """Delete files the previous export wrote and this one does not (only inside ``folder``)."""
    removed = []
    root = folder.resolve()
    for rel in previous:
        if rel in current:
            continue
        path = (folder / rel).resolve()
        if root not in path.parents or not path.is_file():
            continue  # never follow a manifest entry out of the export folder
        with contextlib.suppress(OSError):
            path.unlink()
            removed.append(rel)
    return tuple(removed)


__all__ = ["FORMATS", "MANIFEST", "ExportResult", "export_project", "parse_formats"]

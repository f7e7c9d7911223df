"""Export a project's animation in every format at once, replacing an old export safely.

Formats (all by default): ``sheet`` (``sprites.png`` + ``sprites.json``), ``frames``
(``frames/<view>_<NN>.png``), ``gif`` (``preview.gif``), ``apng`` (``preview.apng``),
``player`` (``player.html``), ``poses`` (``poses.json``) and ``godot``
(``sprites.tres``).

Safety: every output is first written into a temporary folder inside ``out`` (same file
system), then moved over its target with ``os.replace``, one file at a time, so no file
is ever seen half-written or missing; the old files are kept aside (hard links) until
all are in place, and put back if any move fails (a crash in the middle of the swap can
leave a mix of old and new complete files, never a partial one). A manifest
(``.herdstudio-export.json``) lists what the export wrote with each file's sha1; it is
written before the swap listing the old and the new files (so an export killed mid-swap
leaves files the next export knows as its own) and again after. The next export:

- replaces only files the manifest names with their recorded content: any other file in
  its way (the user's own ``player.html``, a file changed since) makes it refuse, naming
  it, unless ``overwrite``;
- never writes or deletes through a link (a linked ``out/frames`` is refused);
- removes only files listed there that it no longer produces (e.g. frames of a cycle
  that got shorter), and only if they still hold what it wrote;
- removes temporary folders of exports killed earlier (it holds a lock on the folder,
  so none can be in use).

An ``out`` inside the project folder is refused. Nothing else in ``out`` is ever touched.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import stat
import tempfile
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from herdstudio import __version__
from herdstudio.core.animate.inbetweens import with_inbetweens
from herdstudio.core.animate.playback import Inbetween, Playback, PlayMode
from herdstudio.core.animate.sprites import SpriteSet, build_sprites
from herdstudio.core.errors import ExportError, HerdstudioError
from herdstudio.core.export.media import (
    encode_apng,
    encode_gif,
    file_stems,
    frame_files,
    godot_sprite_frames,
    poses_document,
    preview_frames,
)
from herdstudio.core.export.player import player_html
from herdstudio.core.export.sheet import pack_sheet, sheet_json
from herdstudio.core.project.atomic import TEMP_PREFIX, atomic_write_json, dumps_json, encode_png
from herdstudio.core.project.lock import folder_lock
from herdstudio.core.project.model import Progress, Project
from herdstudio.core.project.safefile import parse_json_bytes, read_limited

FORMATS = ("sheet", "frames", "gif", "apng", "player", "poses", "godot")
MANIFEST = ".herdstudio-export.json"
EXPORT_LOCK = None
"""Exports lock the export folder itself (no lock file is left in OUT)."""
EXPORT_LOCK_WAIT = 5.0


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
    overwrite: bool = False,
) -> ExportResult:
    """Write the chosen formats of the project's animation into the folder ``out``.

    Every view with a cycle is exported, in sync through the project's link. ``fps``
    defaults to the project parameter; ``sprite_sets`` reuses sprites already built.
    ``inbetween`` ("dissolve" or "morph") adds ``inbetweens`` frames per step and
    multiplies the frame rate to match (``export_inbetweens``).
    Raises ``ExportError`` (nothing is changed in ``out``) when there is nothing to
    export or ``out`` cannot be written, lies inside the project folder, or holds files
    herdstudio did not write where it would write (unless ``overwrite``); ``Cancelled``
    from ``progress`` likewise.
    """
    started = time.perf_counter()
    chosen = parse_formats(formats)
    folder = Path(out)
    _check_folder(folder)
    _check_outside_project(folder, project)
    playback = Playback.from_project(project, fps=fps, speed=speed, mode=mode)
    views = playback.views
    steps = len(views) + len(chosen) + 1
    done = 0

    def step() -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, steps)

    sets = dict(sprite_sets or {})
    for view in views:
        if view not in sets:
            sets[view] = build_sprites(project, view)
        step()
    if inbetween != "none":
        sets, playback = with_inbetweens(sets, playback, method=inbetween, count=inbetweens)
    files = _render(project, sets, playback, chosen, step)
    notes = tuple(
        f"view {v!r}: no photo found, sprites are silhouettes of the masks"
        for v in views
        if sets[v].source == "silhouette"
    )
    removed = _install(folder, files, overwrite)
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
    name = name.encode("utf-8", "replace").decode("utf-8")  # a folder name not in UTF-8
    return f"{name} — herdstudio" if name else "herdstudio sprite"


def _check_outside_project(folder: Path, project: Project) -> None:
    """Refuse an export folder inside the project (a save would delete or mix its files)."""
    if project.folder is None:
        return
    try:
        inside = folder.resolve().is_relative_to(Path(project.folder).resolve())
    except (OSError, RuntimeError):
        inside = False
    if inside:
        raise ExportError(
            f"cannot export into {folder}: it is inside the project folder {project.folder}; "
            "choose a folder outside it"
        )


def _check_folder(folder: Path) -> None:
    if folder.exists() and not folder.is_dir():
        raise ExportError(f"cannot export into {folder}: it is a file, not a folder")
    for sub in ("frames",):
        if (folder / sub).exists() and not (folder / sub).is_dir():
            raise ExportError(
                f"cannot export into {folder}: {folder / sub} is a file, not a folder"
            )


def _install(folder: Path, files: Mapping[str, bytes], overwrite: bool) -> tuple[str, ...]:
    """Write ``files`` into a temporary folder in ``folder``, then swap each into place.

    All or nothing: if any swap fails, the files already swapped are put back. Only files
    the manifest says herdstudio wrote are replaced (others only with ``overwrite``).
    """
    if folder.is_dir():  # refuse before touching anything (checked again under the lock)
        _check_ownership(folder, files, _read_manifest(folder), overwrite)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ExportError(f"cannot create the export folder {folder}: {error.strerror}") from None
    try:
        with folder_lock(folder, wait=EXPORT_LOCK_WAIT, name=EXPORT_LOCK, what="export folder"):
            return _install_locked(folder, files, overwrite)
    except OSError as error:
        raise ExportError(f"cannot write the export into {folder}: {error}") from None


def _install_locked(folder: Path, files: Mapping[str, bytes], overwrite: bool) -> tuple[str, ...]:
    """``_install`` with the export folder's lock held (no other export runs in it)."""
    _remove_leftovers(folder)
    previous = _read_manifest(folder)
    _check_ownership(folder, files, previous, overwrite)
    temp = Path(tempfile.mkdtemp(prefix=TEMP_PREFIX + "export-", dir=folder))
    try:
        for rel, data in files.items():
            _write_synced(temp / "new" / rel, data)
        new = {rel: _digest(data) for rel, data in files.items()}
        old_manifest = _keep_aside(folder / MANIFEST, temp / "old-manifest")
        # A journal first: an export killed mid-swap leaves files that are old or new,
        # and the next export must know both as its own.
        _write_manifest(folder, _journal(previous, new))
        try:
            _swap_in(folder, temp, list(files))
        except OSError:
            _restore(old_manifest, folder / MANIFEST)
            raise
        removed = _remove_stale(folder, previous, set(files))
        _write_manifest(folder, {rel: [digest] for rel, digest in new.items()})
    finally:
        _remove_tree(temp)
    return removed


def _journal(
    previous: Mapping[str, list[str] | None], new: Mapping[str, str]
) -> dict[str, list[str]]:
    """Every file of the old and the new export, each with its old and new digests."""
    journal: dict[str, list[str]] = {}
    for rel in {*previous, *new}:
        digests = set(previous.get(rel) or ()) | ({new[rel]} if rel in new else set())
        journal[rel] = sorted(digests)
    return journal


def _digest(data: bytes) -> str:
    return hashlib.sha1(data).hexdigest()


def _file_digest(path: Path) -> str | None:
    """The sha1 of a regular file (not followed through a link), or None."""
    try:
        if not stat.S_ISREG(path.lstat().st_mode):
            return None
        return _digest(path.read_bytes())
    except OSError:
        return None


def _write_manifest(folder: Path, digests: Mapping[str, list[str]]) -> None:
    files = sorted(digests)
    document = {"app": "herdstudio", "version": __version__, "files": files}
    document["sha1"] = {rel: list(digests[rel]) for rel in files}
    atomic_write_json(folder / MANIFEST, document)


def _keep_aside(path: Path, aside: Path) -> Path | None:
    """A hard link (or copy) of ``path`` at ``aside``, to put back on failure; None if absent.

    ``path`` stays in place meanwhile, so a reader never finds it missing. A link is
    kept as a link.
    """
    if not (path.exists() or path.is_symlink()):
        return None
    try:
        os.link(path, aside, follow_symlinks=False)
    except OSError:
        if path.is_symlink():
            os.symlink(os.readlink(path), aside)
        else:
            shutil.copy2(path, aside, follow_symlinks=False)
    return aside


def _restore(aside: Path | None, path: Path) -> None:
    with contextlib.suppress(OSError):
        if aside is None:
            path.unlink(missing_ok=True)
        else:
            os.replace(aside, path)


def _remove_tree(path: Path) -> None:
    """Remove a temporary export folder (never following a link out of it)."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)


def _remove_leftovers(folder: Path) -> None:
    """Temporary files and folders of earlier exports killed mid-way (the lock is held)."""
    for path in folder.iterdir():
        if not path.name.startswith(TEMP_PREFIX):
            continue
        with contextlib.suppress(OSError):
            if path.is_symlink() or path.is_file():
                path.unlink()
            elif path.is_dir():
                _remove_tree(path)


def _linked_parent(folder: Path, rel: str) -> Path | None:
    """The first folder between ``folder`` and ``folder/rel`` that is a link or not a folder."""
    path = folder
    for part in PurePosixPath(rel).parts[:-1]:
        path = path / part
        if path.is_symlink() or (path.exists() and not path.is_dir()):
            return path
    return None


def _check_ownership(
    folder: Path, files: Iterable[str], previous: Mapping[str, list[str] | None], overwrite: bool
) -> None:
    """Refuse to write through links, over folders, or (unless ``overwrite``) over user files."""
    foreign = []
    for rel in files:
        bad = _linked_parent(folder, rel)
        if bad is not None:
            kind = "a link" if bad.is_symlink() else "a file"
            raise ExportError(
                f"cannot export into {folder}: {bad} is {kind}, not a folder "
                "(herdstudio never writes through links); remove it or choose another folder"
            )
        target = folder / rel
        if target.is_dir() and not target.is_symlink():
            raise ExportError(f"cannot export into {folder}: {target} is a folder")
        if not (target.exists() or target.is_symlink()):
            continue
        known = previous.get(rel, ())
        if target.is_symlink() or (known is not None and _file_digest(target) not in known):
            foreign.append(rel)
    if foreign and not overwrite:
        names = ", ".join(str(folder / rel) for rel in foreign[:3])
        more = f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
        raise ExportError(
            f"{names}{more} in the export folder were not written by herdstudio (or were "
            "changed since); nothing was exported. Move them away, choose another folder, "
            "or export with --overwrite to replace them"
        )


def _swap_in(folder: Path, temp: Path, names: list[str]) -> None:
    """Move each new file over its target (never missing for a moment), undoing on failure."""
    done: list[tuple[Path, Path | None]] = []
    created: list[Path] = []
    try:
        for rel in names:
            target = folder / rel
            for parent in reversed(target.relative_to(folder).parents[:-1]):
                if not (folder / parent).is_dir():
                    (folder / parent).mkdir()
                    created.append(folder / parent)
            saved = None
            if target.exists() or target.is_symlink():
                saved = temp / "old" / rel
                saved.parent.mkdir(parents=True, exist_ok=True)
                _keep_aside(target, saved)
            done.append((target, saved))
            os.replace(temp / "new" / rel, target)
    except OSError:
        for target, saved in reversed(done):
            _restore(saved, target)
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


def _manifest_entry(rel: object) -> bool:
    """Whether a manifest entry is a plain relative path inside the export folder."""
    if not isinstance(rel, str) or not rel or "\x00" in rel or "\\" in rel:
        return False
    pure = PurePosixPath(rel)
    return not pure.is_absolute() and ".." not in pure.parts and "." not in rel.split("/")


def _read_manifest(folder: Path) -> dict[str, list[str] | None]:
    """What a previous export wrote: path -> its sha1s (None: not recorded, an old manifest).

    An unreadable or damaged manifest lists nothing (so its files count as the user's).
    """
    path = folder / MANIFEST
    if path.is_symlink():
        return {}
    try:
        data = parse_json_bytes(read_limited(path, what="export manifest"), str(path))
        files, digests = data["files"], data.get("sha1", {})
    except (HerdstudioError, KeyError, TypeError, AttributeError):
        return {}
    if not isinstance(files, list) or not isinstance(digests, dict):
        return {}
    result: dict[str, list[str] | None] = {}
    for rel in files:
        if _manifest_entry(rel):
            known = digests.get(rel)
            ok = isinstance(known, list) and all(isinstance(d, str) for d in known)
            result[rel] = list(known) if ok else None
    return result


def _remove_stale(
    folder: Path, previous: Mapping[str, list[str] | None], current: set[str]
) -> tuple[str, ...]:
    """Delete files the previous export wrote and this one does not, as it wrote them.

    Links are never followed (nor deleted), and a file changed since is the user's now.
    """
    removed = []
    for rel in sorted(previous):
        if rel in current or _linked_parent(folder, rel) is not None:
            continue
        path = folder / rel
        known = previous[rel]
        digest = _file_digest(path)
        if digest is None or (known is not None and digest not in known):
            continue
        with contextlib.suppress(OSError):
            path.unlink()
            removed.append(rel)
    return tuple(removed)


__all__ = ["FORMATS", "MANIFEST", "ExportResult", "export_project", "parse_formats"]

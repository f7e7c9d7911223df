"""Putting an export's files into its folder: atomically, and only over files herdstudio wrote.

Every output is first written into a temporary folder inside ``out`` (same file
system), then moved over its target with ``os.replace``, one file at a time, so no file
is ever seen half-written or missing; the old files are kept aside (hard links) until
all are in place, and put back if any move fails (a crash in the middle of the swap can
leave a mix of old and new complete files, never a partial one). A manifest
(``.herdstudio-export.json``) lists what the export wrote with each file's sha1; it is
written before the swap listing the old and the new files (so an export killed mid-swap
leaves files the next export knows as its own) and again after. The next export:

- replaces only files the manifest names with their recorded content (an entry without
  a sha1 is not trusted): any other file in its way (the user's own ``player.html``, a
  file changed since) makes it refuse, naming it, unless ``overwrite``; a protected file
  (the project's photo, a command's input) is refused even then;
- never writes or deletes through a link (a linked ``out/frames`` is refused);
- removes only files listed there that it no longer produces (e.g. frames of a cycle
  that got shorter), and only if they still hold what it wrote;
- removes temporary folders of exports killed earlier (it holds a lock on the folder,
  so none can be in use).

Nothing else in ``out`` is ever touched.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import stat
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path, PurePosixPath

from herdstudio import __version__
from herdstudio.core.errors import ExportError, HerdstudioError
from herdstudio.core.project.disk.atomic import TEMP_PREFIX, atomic_write_json
from herdstudio.core.project.disk.lock import folder_lock
from herdstudio.core.project.disk.safefile import parse_json_bytes, read_limited
from herdstudio.core.project.outputs import Protected

MANIFEST = ".herdstudio-export.json"
EXPORT_LOCK = None
"""Exports lock the export folder itself (no lock file is left in OUT)."""
EXPORT_LOCK_WAIT = 5.0
"""Seconds an export waits for another export into the same folder."""


def install_files(
    folder: Path,
    files: Mapping[str, bytes],
    *,
    overwrite: bool = False,
    protected: Protected | None = None,
    manifest: str = MANIFEST,
) -> tuple[str, ...]:
    """Write ``files`` into a temporary folder in ``folder``, then swap each into place.

    All or nothing: if any swap fails, the files already swapped are put back. Only files the
    manifest says herdstudio wrote (with their sha1) are replaced (others only with
    ``overwrite``); a ``protected`` file (a photo, an input) never.

    Parameters
    ----------
    folder : Path
        The output folder (created if missing).
    files : mapping of str to bytes
        Relative file name to content.
    overwrite : bool
        Replace files herdstudio did not write.
    protected : Protected, optional
        Files never to replace.
    manifest : str
        The manifest file's name (``export-masks`` keeps its own, so the two never delete
        each other's files).

    Returns
    -------
    tuple of str
        Files of the previous export that were removed.

    Raises
    ------
    ExportError
        Naming the files it refuses to replace, or why the folder cannot be written.
    """
    guard = protected or Protected()
    if folder.is_dir():  # refuse before touching anything (checked again under the lock)
        _check_ownership(folder, files, _read_manifest(folder / manifest), overwrite, guard)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ExportError(f"cannot create the export folder {folder}: {error.strerror}") from None
    try:
        with folder_lock(folder, wait=EXPORT_LOCK_WAIT, name=EXPORT_LOCK, what="export folder"):
            return _install_locked(folder, files, overwrite, guard, folder / manifest)
    except OSError as error:
        raise ExportError(f"cannot write the export into {folder}: {error}") from None


def _install_locked(
    folder: Path, files: Mapping[str, bytes], overwrite: bool, guard: Protected, manifest: Path
) -> tuple[str, ...]:
    """``install_files`` with the export folder's lock held (no other export runs in it)."""
    _remove_leftovers(folder)
    previous = _read_manifest(manifest)
    _check_ownership(folder, files, previous, overwrite, guard)
    temp = Path(tempfile.mkdtemp(prefix=TEMP_PREFIX + "export-", dir=folder))
    try:
        for rel, data in files.items():
            _write_synced(temp / "new" / rel, data)
        new = {rel: _digest(data) for rel, data in files.items()}
        old_manifest = _keep_aside(manifest, temp / "old-manifest")
        # A journal first: an export killed mid-swap leaves files that are old or new,
        # and the next export must know both as its own.
        _write_manifest(manifest, _journal(previous, new))
        try:
            _swap_in(folder, temp, list(files))
        except OSError:
            _restore(old_manifest, manifest)
            raise
        removed = _remove_stale(folder, previous, set(files), guard)
        _write_manifest(manifest, {rel: [digest] for rel, digest in new.items()})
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


def _write_manifest(path: Path, digests: Mapping[str, list[str]]) -> None:
    files = sorted(digests)
    document = {"app": "herdstudio", "version": __version__, "files": files}
    document["sha1"] = {rel: list(digests[rel]) for rel in files}
    atomic_write_json(path, document)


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
    folder: Path,
    files: Iterable[str],
    previous: Mapping[str, list[str] | None],
    overwrite: bool,
    guard: Protected,
) -> None:
    """Refuse to write through links, over folders, guarded files, or (unless ``overwrite``)
    over files the manifest does not record with the sha1 they hold (the user's)."""
    foreign = []
    for rel in files:
        problem = guard.problem(folder / rel)
        if problem is not None:
            raise ExportError(f"cannot write {folder / rel}: {problem}; choose another folder")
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
        if target.is_symlink() or _file_digest(target) not in (previous.get(rel) or ()):
            foreign.append(rel)
    if foreign and not overwrite:
        names = ", ".join(str(folder / rel) for rel in foreign[:3])
        more = f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
        raise ExportError(
            f"{names}{more} in the export folder were not written by herdstudio (or were "
            "changed since); nothing was exported. Move them away, choose another folder, "
            "or allow replacing them (--overwrite; in the export dialog: Replace files "
            "herdstudio did not write)",
            files=tuple(foreign),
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


def _read_manifest(path: Path) -> dict[str, list[str] | None]:
    """What a previous export wrote: path -> its sha1s (None: not recorded, an old manifest).

    An unreadable or damaged manifest lists nothing (so its files count as the user's).
    """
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
    folder: Path, previous: Mapping[str, list[str] | None], current: set[str], guard: Protected
) -> tuple[str, ...]:
    """Delete files the previous export wrote and this one does not, as it wrote them.

    Links are never followed (nor deleted); a file changed since is the user's now, and
    an entry without a recorded sha1 is never trusted.
    """
    removed = []
    for rel in sorted(previous):
        if rel in current or _linked_parent(folder, rel) is not None:
            continue
        path = folder / rel
        digest = _file_digest(path)
        if digest is None or digest not in (previous[rel] or ()) or guard.problem(path):
            continue
        with contextlib.suppress(OSError):
            path.unlink()
            removed.append(rel)
    return tuple(removed)

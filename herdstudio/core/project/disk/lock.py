"""An advisory lock on a folder, taken by every writer of a project (or of an export).

The lock is a kernel lock (``flock``; ``msvcrt.locking`` on Windows) on a small file in
the folder, ``.herdstudio.lock``, which also holds the holder's pid, host and start time
so that a refused writer can name it. The kernel drops the lock when its holder dies, so
a lock left by a killed process is broken by the next writer without any guessing from
pids; the file itself is never deleted (deleting a lock file races with its next user)
and is emptied on release, so an idle folder's contents do not change from save to save.
On a file system that cannot lock at all (some network shares) writers go ahead unlocked,
as before, rather than never saving.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import socket
import time
from collections.abc import Iterator
from pathlib import Path

from herdstudio.core.errors import ProjectLockedError

LOCK_FILE = ".herdstudio.lock"
DEFAULT_WAIT = 5.0
"""Seconds a writer waits for another writer of the same folder before refusing."""
_POLL = 0.05
_UNSUPPORTED = {errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL}
"""flock errors meaning the file system cannot lock (some network shares)."""

try:  # POSIX
    import fcntl

    def _try_lock(fd: int) -> bool:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        except OSError as error:
            if error.errno in _UNSUPPORTED:  # a file system without locks: write unlocked
                return True
            raise
        return True

    def _unlock(fd: int) -> None:
        with contextlib.suppress(OSError):
            fcntl.flock(fd, fcntl.LOCK_UN)

except ImportError:  # pragma: no cover - Windows
    import msvcrt

    def _try_lock(fd: int) -> bool:
        os.lseek(fd, 0, os.SEEK_SET)
        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        except OSError:
            return False
        return True

    def _unlock(fd: int) -> None:
        os.lseek(fd, 0, os.SEEK_SET)
        msvcrt.locking(fd, msvcrt.LK_UNLCK, 1)


def lock_holder(folder: str | os.PathLike[str], name: str = LOCK_FILE) -> str:
    """Who holds (or last held) the lock of ``folder``, as text for a message.

    Parameters
    ----------
    folder : str or os.PathLike
        The locked folder.
    name : str
        The lock file's name inside it.

    Returns
    -------
    str
        "process PID on HOST (since TIME)" from the lock file, else "another process".
    """
    try:
        with open(Path(folder) / name, "rb") as handle:
            info = json.loads(handle.read(4096).decode("utf-8"))
        return f"process {int(info['pid'])} on {info['host']} (since {info['since']})"
    except (OSError, ValueError, KeyError, TypeError):
        return "another process"


@contextlib.contextmanager
def folder_lock(
    folder: str | os.PathLike[str],
    *,
    wait: float = DEFAULT_WAIT,
    name: str | None = LOCK_FILE,
    what: str = "project",
) -> Iterator[Path]:
    """Hold the advisory lock of an existing ``folder``; wait up to ``wait`` s for it.

    Parameters
    ----------
    folder : str or os.PathLike
        The project or export folder.
    wait : float
        Seconds to wait for another holder to let go.
    name : str or None
        The lock file's name; None locks the folder itself (POSIX), leaving no file in it
        but naming no holder.
    what : str
        What the folder is, for the message.

    Yields
    ------
    Path
        The lock file (or the folder).

    Raises
    ------
    ProjectLockedError
        Naming the holder when the lock stays taken.
    OSError
        When the lock file cannot be opened (a read-only folder, say).
    """
    folder = Path(folder)
    if name is None and os.name == "nt":  # pragma: no cover - folders cannot be opened there
        yield folder
        return
    path = folder / name if name is not None else folder
    nofollow = getattr(os, "O_NOFOLLOW", 0) if name is not None else 0
    flags = os.O_RDWR | os.O_CREAT if name is not None else os.O_RDONLY
    fd = os.open(path, flags | nofollow | getattr(os, "O_CLOEXEC", 0), 0o644)
    try:
        deadline = time.monotonic() + max(0.0, wait)
        while not _try_lock(fd):
            if time.monotonic() >= deadline:
                holder = lock_holder(folder, name) if name else "another herdstudio process"
                raise ProjectLockedError(
                    f"the {what} is being written by {holder}; "
                    f"waited {wait:g} s: try again when it is done",
                    file=str(folder),
                )
            time.sleep(_POLL)
        if name is not None:
            _write_holder(fd)
        try:
            yield path
        finally:
            if name is not None:
                with contextlib.suppress(OSError):
                    os.ftruncate(fd, 0)
            _unlock(fd)
    finally:
        os.close(fd)


def _write_holder(fd: int) -> None:
    """Record this process as the holder (best effort: the lock itself is the kernel's)."""
    info = {
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "since": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    with contextlib.suppress(OSError):
        os.ftruncate(fd, 0)
        os.lseek(fd, 0, os.SEEK_SET)
        os.write(fd, json.dumps(info).encode("utf-8"))

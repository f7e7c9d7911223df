"""The ``herdstudio`` command line: argparse subcommands over the core.

Each subcommand lives in a module of ``herdstudio.commands`` that offers
``register(subparsers)``; this module only assembles them and turns every user error
into one line on stderr and exit code 2: a ``HerdstudioError``, an ``OSError`` about a
file the user named (disk full, permission denied, a folder where a file was expected),
running out of memory, and argparse's own usage errors. Control characters and
undecodable bytes in names are shown escaped, so a file name cannot forge output lines.
The GUI is imported lazily, by the ``gui`` subcommand alone, so the rest never loads Qt.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from typing import NoReturn

from herdstudio import __version__
from herdstudio.commands import cut, export, fitting, gui, masks, ordering, project
from herdstudio.core.errors import HerdstudioError, printable

COMMAND_MODULES = (project, cut, masks, ordering, fitting, export, gui)


class OneLineParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line (the usage is in ``--help``)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {printable(message)} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser, one subparser per command."""
    parser = OneLineParser(
        prog="herdstudio",
        description="Turn one still photo of a herd or flock into an animated sprite.",
    )
    parser.add_argument("--version", action="version", version=f"herdstudio {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in COMMAND_MODULES:
        module.register(subparsers)
    return parser


def os_error_message(error: OSError) -> str:
    """``PATH: reason`` for an OSError (``[Errno N]`` and Python's quoting left out)."""
    reason = error.strerror or str(error) or type(error).__name__
    names = [str(n) for n in (error.filename, error.filename2) if n is not None]
    return f"{' -> '.join(names)}: {reason}" if names else reason


def main(argv: Sequence[str] | None = None) -> int:
    """Run one subcommand; returns the process exit code."""
    _tolerant_output()
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        with _terminate_as_exit(args.command != "gui"):  # Qt's loop keeps its own
            return int(args.func(args) or 0)
    except HerdstudioError as error:
        return _fail(args.command, str(error))
    except OSError as error:
        if isinstance(error, BrokenPipeError):
            # The reader went away (e.g. `| head`): not an error of ours; silence the flush.
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - lives until the process exits
            return 0
        return _fail(args.command, os_error_message(error))
    except MemoryError:
        return _fail(args.command, "not enough memory for this input (is a file far too large?)")
    except RecursionError:
        return _fail(args.command, "the input is nested too deeply to process")
    except KeyboardInterrupt:
        print(f"herdstudio {args.command}: interrupted", file=sys.stderr)
        return 130


@contextlib.contextmanager
def _terminate_as_exit(enabled: bool = True) -> Iterator[None]:
    """SIGTERM unwinds like Ctrl+C (temporary files are removed on the way), then exits 143."""
    if not enabled or threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGTERM)

    def stop(signum: int, frame: object) -> None:
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _tolerant_output() -> None:
    """Print names that are not valid text (a folder name in Latin-1) escaped, not crash."""
    for stream in (sys.stdout, sys.stderr):
        if getattr(stream, "errors", None) == "strict":
            with contextlib.suppress(AttributeError, ValueError, io.UnsupportedOperation):
                stream.reconfigure(errors="backslashreplace")


def _fail(command: str, message: str) -> int:
    """Print one error line (escaped) on stderr; the exit code of a user error."""
    print(f"herdstudio {command}: error: {printable(message)}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main())

"""The ``herdstudio`` command line: argparse subcommands over the core.

Each subcommand lives in a module of ``herdstudio.commands`` that offers
``register(subparsers)``; this module only assembles them and turns a user error
(``HerdstudioError``) into one line on stderr and exit code 2. The GUI is imported
lazily, by the ``gui`` subcommand alone, so the rest never loads Qt.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from herdstudio import __version__
from herdstudio.commands import cut, export, fitting, gui, masks, ordering, project
from herdstudio.core.errors import HerdstudioError

COMMAND_MODULES = (project, cut, masks, ordering, fitting, export, gui)


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser, one subparser per command."""
    parser = argparse.ArgumentParser(
        prog="herdstudio",
        description="Turn one still photo of a herd or flock into an animated sprite.",
    )
    parser.add_argument("--version", action="version", version=f"herdstudio {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in COMMAND_MODULES:
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one subcommand; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args) or 0)
    except HerdstudioError as error:
        print(f"herdstudio {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"herdstudio {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (e.g. `| head`): not an error of ours; silence the flush.
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - lives until the process exits
        return 0


if __name__ == "__main__":
    raise SystemExit(main())

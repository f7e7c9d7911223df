"""Subcommand ``gui``: start the desktop application, or render it to a PNG and exit.

``herdstudio gui [PROJECT] [--panel cut|graph|skeleton|playback] [--screenshot FILE.png]``.
Qt is imported inside the command only, so the rest of the CLI never loads it. With
``--screenshot`` the window opens offscreen (when there is no display) with settings and
recovery files in a throw-away folder, the cycle computed and the first snapshot selected.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from herdstudio.core.errors import HerdstudioError

PANELS = ("cut", "graph", "skeleton", "playback")
SCREENSHOT_SIZE = (1440, 900)
SETTLE_SECONDS = 120.0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this module's subcommands to the CLI."""
    parser = subparsers.add_parser(
        "gui",
        help="start the desktop application",
        description="Start the herdstudio desktop application.",
    )
    parser.add_argument(
        "project", nargs="?", type=Path, help="a project folder, a photo or a folder of photos"
    )
    parser.add_argument("--panel", choices=PANELS, default="cut", help="the panel to show first")
    parser.add_argument(
        "--screenshot",
        type=Path,
        metavar="FILE.png",
        help="render the window to this PNG and exit (works without a display)",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Start the GUI, or make a screenshot."""
    if args.project is not None and not args.project.exists():
        raise HerdstudioError(f"{args.project}: no such project, photo or folder")
    if args.screenshot is None:
        from herdstudio.gui.app import main

        return main(args.project, args.panel)
    return screenshot(args.project, args.panel, args.screenshot)


def screenshot(project: Path | None, panel: str, out: Path) -> int:
    """Open ``project`` on ``panel``, render the window to ``out`` (PNG) and exit."""
    if out.suffix.lower() != ".png":
        raise HerdstudioError(f"{out}: the screenshot must be a .png file")
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    with tempfile.TemporaryDirectory(prefix="herdstudio-shot-") as scratch:
        os.environ["HERDSTUDIO_SETTINGS"] = str(Path(scratch) / "settings.ini")
        os.environ["HERDSTUDIO_RECOVERY_DIR"] = str(Path(scratch) / "recovery")
        from herdstudio.gui.app import application
        from herdstudio.gui.screenshot import prepare_window, render_window

        app = application()
        window = prepare_window(project, panel, size=SCREENSHOT_SIZE, timeout=SETTLE_SECONDS)
        try:
            render_window(window, out)
        finally:
            window.document.closed()
            window.deleteLater()
            app.processEvents()
    print(f"wrote {out}", file=sys.stderr)
    return 0

"""Browser test fixtures: headless Chromium (skip without it), Phaser from tests/js, exports."""

from __future__ import annotations

import functools
import http.server
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from cdp import Browser, find_chromium

REPO = Path(__file__).resolve().parents[2]
PHASER = REPO / "tests" / "js" / "node_modules" / "phaser" / "dist" / "phaser.min.js"


@pytest.fixture(scope="session")
def browser() -> Iterator[Browser]:
    binary = find_chromium()
    if binary is None:
        pytest.skip("headless Chromium not found: install Debian's 'chromium' (.ci/setup-browser)")
    with Browser(binary) as instance:
        yield instance


@pytest.fixture(scope="session")
def phaser_js() -> Path:
    if not PHASER.is_file():
        pytest.skip(
            f"Phaser not installed at {PHASER}: run 'npm ci' in tests/js (.ci/setup-browser)"
        )
    return PHASER


@pytest.fixture(scope="session")
def synthetic_export(tmp_path_factory) -> Path:
    """A two-view synthetic project exported in every format, at 30 fps (fast to watch)."""
    from export_synth import make_link, synthetic_project

    from herdstudio.core.export import export_project

    folder = tmp_path_factory.mktemp("browser")
    project = synthetic_project(folder / "photos", views=(("side", 6, "half"), ("top", 5, "full")))
    project.link = make_link(project, shift=3)
    export_project(project, folder / "out", fps=30)
    return folder / "out"


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:  # noqa: A002 - stdlib name
        pass


@pytest.fixture
def serve() -> Iterator:
    """``serve(folder)`` -> base URL of a static server on 127.0.0.1 for that folder."""
    servers = []

    def start(folder: Path) -> str:
        handler = functools.partial(_QuietHandler, directory=str(folder))
        server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        servers.append(server)
        return f"http://127.0.0.1:{server.server_address[1]}/"

    yield start
    for server in servers:
        server.shutdown()
        server.server_close()

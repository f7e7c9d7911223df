"""Browser test fixtures: headless Chromium (skip without it), Phaser from tests/js, exports."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from browser.cdp import Browser, find_chromium
from browser.checks import PHASER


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
    from factories.export_synth import make_link, synthetic_project

    from herdstudio.core.export.folder import export_project

    folder = tmp_path_factory.mktemp("browser")
    project = synthetic_project(folder / "photos", views=(("side", 6, "half"), ("top", 5, "full")))
    project.link = make_link(project, shift=3)
    export_project(project, folder / "out", fps=30)
    return folder / "out"

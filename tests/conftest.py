"""Shared test set-up: Qt runs offscreen; paths to the shared real data."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

REPO = Path(__file__).resolve().parent.parent
SHARED_DATA = REPO.parent / "shared" / "data"


@pytest.fixture
def shared_data() -> Path:
    """``../shared/data`` beside the repository; tests that need it skip where it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real data not found at {SHARED_DATA} (the shared/ folder beside the repo)")
    return SHARED_DATA


@pytest.fixture
def rng():
    import numpy as np

    return np.random.default_rng(12345)


@pytest.fixture(autouse=True)
def own_sprite_cache(monkeypatch, tmp_path_factory) -> None:
    """Playback sprites are kept in a folder of the test run, never in the user's cache."""
    if "HERDSTUDIO_CACHE_DIR" not in os.environ:
        monkeypatch.setenv("HERDSTUDIO_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "cache"))

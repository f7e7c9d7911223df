"""Fixtures of the hostile CLI suite: one pristine set of files, a private copy per test."""

from __future__ import annotations

from pathlib import Path

import pytest
from factories.hostile import Scene, build_pristine, make_scene


@pytest.fixture(scope="session")
def pristine(tmp_path_factory) -> Path:
    """The scene's files, made once for the whole suite (tests only ever see copies)."""
    return build_pristine(tmp_path_factory.mktemp("hostile"))


@pytest.fixture
def scene(pristine, tmp_path) -> Scene:
    """A private copy of the pristine files, to damage at will."""
    return make_scene(pristine, tmp_path)

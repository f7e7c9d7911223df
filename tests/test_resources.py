"""Bundled resources are found in the checkout and in an installed wheel."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

import herdstudio

REPO = Path(__file__).resolve().parent.parent


def test_resources_dir_resolves_in_the_checkout():
    folder = herdstudio.resources_dir()
    assert folder.is_dir()
    assert (folder / "README.md").is_file()
    assert folder.resolve() == (REPO / "resources").resolve()


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    if importlib.util.find_spec("hatchling") is None:
        pytest.skip("hatchling is not installed: cannot build the wheel offline")
    out = tmp_path_factory.mktemp("wheel")
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            str(REPO),
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "-q",
            "-w",
            str(out),
        ],
        capture_output=True,
        text=True,
        env={**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1"},
    )
    assert result.returncode == 0, result.stderr
    (path,) = out.glob("herdstudio-*.whl")
    return path


@pytest.mark.slow
def test_wheel_contains_the_resources(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    assert "herdstudio/resources/README.md" in names
    bundled = {
        n.removeprefix("herdstudio/") for n in names if n.startswith("herdstudio/resources/")
    }
    in_repo = {
        p.relative_to(REPO).as_posix()
        for p in (REPO / "resources").rglob("*")
        if p.is_file() and not p.name.startswith(".")
    }
    assert in_repo <= bundled
    assert not [n for n in names if n.startswith(("tests/", "resources/"))]


@pytest.mark.slow
def test_installed_wheel_finds_its_resources(wheel, tmp_path):
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)  # what an install puts in site-packages
    code = textwrap.dedent(
        """
        import sys, herdstudio
        folder = herdstudio.resources_dir()
        print(herdstudio.__file__)
        print(folder)
        assert (folder / "README.md").is_file()
        """
    )
    result = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(site)},
    )
    assert result.returncode == 0, result.stderr
    module_file, folder = result.stdout.split()
    assert Path(module_file).is_relative_to(site)  # the wheel's copy, not the checkout
    assert Path(folder) == site / "herdstudio" / "resources"

"""The layers are enforced: import-linter's contracts catch a core module importing the GUI,
and the core imports with Qt blocked (the Qt-free job of ``.ci/run``)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
LINT_IMPORTS = shutil.which("lint-imports", path=str(Path(sys.executable).parent)) or shutil.which(
    "lint-imports"
)


def _lint(root: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(root)}
    return subprocess.run(
        [LINT_IMPORTS, "--no-cache"], cwd=root, env=env, capture_output=True, text=True
    )


@pytest.mark.skipif(LINT_IMPORTS is None, reason="import-linter is not installed")
def test_lint_imports_fails_when_a_core_module_imports_the_gui(tmp_path):
    shutil.copytree(REPO / "herdstudio", tmp_path / "herdstudio")
    shutil.copy(REPO / "pyproject.toml", tmp_path)
    kept = _lint(tmp_path)
    assert kept.returncode == 0, kept.stdout + kept.stderr
    module = tmp_path / "herdstudio" / "core" / "cut" / "edges.py"
    module.write_text(module.read_text() + "\nimport herdstudio.gui.session  # noqa: E402\n")
    broken = _lint(tmp_path)
    assert broken.returncode != 0
    assert "BROKEN" in broken.stdout
    assert "herdstudio.core.cut.edges -> herdstudio.gui.session" in broken.stdout


@pytest.mark.skipif(LINT_IMPORTS is None, reason="import-linter is not installed")
def test_lint_imports_fails_when_a_panel_imports_another(tmp_path):
    shutil.copytree(REPO / "herdstudio", tmp_path / "herdstudio")
    shutil.copy(REPO / "pyproject.toml", tmp_path)
    module = tmp_path / "herdstudio" / "gui" / "panels" / "playback_panel.py"
    module.write_text(module.read_text() + "\nimport herdstudio.gui.cut.panel  # noqa: E402\n")
    broken = _lint(tmp_path)
    assert broken.returncode != 0
    assert "The panels never import each other" in broken.stdout and "BROKEN" in broken.stdout


def test_the_core_imports_with_qt_blocked():
    code = (
        "import pkgutil, importlib, tests.qtfree, herdstudio.core as core\n"
        "names = [m.name for m in pkgutil.walk_packages(core.__path__, 'herdstudio.core.')]\n"
        "for name in names: importlib.import_module(name)\n"
        "try:\n    import PySide6.QtCore\nexcept ImportError: print(len(names), 'ok')\n"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.split()[1] == "ok" and int(result.stdout.split()[0]) > 40


def test_a_panel_that_cannot_be_imported_is_an_error_not_a_placeholder():
    code = (
        "import sys\n"
        "sys.modules['herdstudio.gui.panels.graph_panel'] = None\n"
        "import herdstudio.gui.main_window\n"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO), "QT_QPA_PLATFORM": "offscreen"}
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True
    )
    assert result.returncode != 0
    assert "ModuleNotFoundError: import of herdstudio.gui.panels.graph_panel" in result.stderr

"""A pytest plugin that makes Qt unimportable, for the Qt-free test job of ``.ci/run``.

``python -m pytest -p tests.qtfree -p no:pytest-qt tests/core`` runs the core's tests (its
doctests included, tests/core/test_doctests.py) as if PySide6 were not installed, as napari
checks its headless layer: any import of PySide6, shiboken6 or pyqtgraph, by the core or by
a test, fails with ``ImportError``.
Blocking at import is quicker in CI than a second virtual environment without PySide6.
"""

from __future__ import annotations

import importlib.abc
import sys

BLOCKED = ("PySide6", "shiboken6", "pyqtgraph")


class QtBlocker(importlib.abc.MetaPathFinder):
    """Refuses to find the blocked top-level packages and everything below them."""

    def find_spec(self, fullname, path=None, target=None):  # noqa: ARG002 - the finder API
        if fullname.split(".")[0] in BLOCKED:
            raise ImportError(f"{fullname} is blocked: this is the Qt-free test job")
        return None


def install() -> None:
    """Block the Qt packages for the rest of the process (refuses if one is loaded)."""
    loaded = sorted({name.split(".")[0] for name in sys.modules} & set(BLOCKED))
    if loaded:
        raise RuntimeError(f"the Qt-free job starts too late: {loaded} already imported")
    if not any(isinstance(finder, QtBlocker) for finder in sys.meta_path):
        sys.meta_path.insert(0, QtBlocker())


install()


def pytest_addoption(parser) -> None:
    """Declare pytest-qt's ``qt_api`` (pytest-qt is off here), so --strict-config passes."""
    parser.addini("qt_api", "pytest-qt's option; unused while Qt is blocked")


def pytest_report_header() -> str:
    return f"Qt-free job: imports of {', '.join(BLOCKED)} are blocked"

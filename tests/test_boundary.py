"""The headless core and the CLI never load Qt (napari's contract, without a tool)."""

from __future__ import annotations

import subprocess
import sys
import textwrap


def test_core_and_cli_never_import_qt():
    code = textwrap.dedent(
        """
        import importlib, pkgutil, sys
        import herdstudio, herdstudio.cli, herdstudio.core as core, herdstudio.commands as cmds
        for package in (core, cmds):
            for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
                importlib.import_module(info.name)
        qt = {"PySide6", "shiboken6", "pyqtgraph"}
        leaked = sorted(m for m in sys.modules if m.split(".")[0] in qt)
        assert not leaked, leaked
        """
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr

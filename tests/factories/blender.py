"""Run a BVH file through Blender's own importer and read back what it made (tests only).

Debian 12's Blender 3.4 opens BVH files with mode "rU", which Python 3.11 removed; the
preamble gives its importer a plain open() (nothing else is patched), then imports the file
named last on Blender's command line into an empty scene as ``arm``, the armature.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

PREAMBLE = """
import bpy, builtins, json, sys
import io_anim_bvh.import_bvh as importer
importer.open = lambda path, mode="r", *a, **k: builtins.open(path, mode.replace("U", ""), *a, **k)
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_anim.bvh(filepath=sys.argv[-1], update_scene_duration=True)
arm = [o for o in bpy.data.objects if o.type == 'ARMATURE'][0]
"""


def blender_or_skip() -> str:
    """The ``blender`` executable, or skip the test with how to install it."""
    blender = shutil.which("blender")
    if blender is None:
        pytest.skip("Blender is not installed (Debian package 'blender'; .ci/setup-blender)")
    return blender


def blender_reads(bvh: Path, script: str, tmp_path: Path) -> dict:
    """What ``script`` (run after ``PREAMBLE``) prints as ``HERDSTUDIO {json}`` for ``bvh``."""
    path = tmp_path / "check.py"
    path.write_text(PREAMBLE + script)
    run = subprocess.run(
        [blender_or_skip(), "-b", "--factory-startup", "--python", str(path), "--", str(bvh)],
        capture_output=True,
        text=True,
        timeout=240,
    )
    lines = [x for x in run.stdout.splitlines() if x.startswith("HERDSTUDIO ")]
    assert lines, f"Blender printed no result:\n{run.stdout[-2000:]}\n{run.stderr[-2000:]}"
    return json.loads(lines[-1].split(" ", 1)[1])

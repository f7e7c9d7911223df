"""Export writes only files it owns: user files, links and the project folder are safe."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from factories.export_synth import synthetic_project

from herdstudio.core.errors import ExportError
from herdstudio.core.export.folder import MANIFEST, export_project
from herdstudio.core.project.disk.atomic import TEMP_PREFIX
from herdstudio.core.project.disk.io import save_project

VIEWS = (("side", 5, "half"),)


@pytest.fixture
def project(tmp_path):
    return synthetic_project(tmp_path / "photos", views=VIEWS)


def shorten(project) -> None:
    """The side cycle loses its last two frames (their files become stale)."""
    cycle = project.cycles["side"]
    project.cycles["side"] = dataclasses.replace(cycle, order=cycle.order[:3])


def tree(folder: Path) -> dict[str, bytes | str]:
    """Every file (bytes) and link (its target) under ``folder``."""
    found: dict[str, bytes | str] = {}
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder).as_posix()
        if path.is_symlink():
            found[rel] = "link:" + os.readlink(path)
        elif path.is_file():
            found[rel] = path.read_bytes()
    return found


@pytest.mark.parametrize("mine", ["player.html", "frames/side_00.png", "sprites.json"])
def test_a_users_own_file_is_not_overwritten(project, tmp_path, mine):
    out = tmp_path / "out"
    (out / mine).parent.mkdir(parents=True, exist_ok=True)
    (out / mine).write_bytes(b"my own work")
    refusal = rf"{out / mine} .*not written by herdstudio.*--overwrite"
    with pytest.raises(ExportError, match=refusal):
        export_project(project, out)
    assert tree(out) == {mine: b"my own work"}  # nothing else written either
    export_project(project, out, overwrite=True)
    assert (out / mine).read_bytes() != b"my own work"


def test_a_file_changed_since_the_export_counts_as_the_users(project, tmp_path):
    out = tmp_path / "out"
    export_project(project, out)
    (out / "sprites.json").write_text("edited by hand")
    before = tree(out)
    with pytest.raises(ExportError, match="sprites.json"):
        export_project(project, out)
    assert tree(out) == before
    # and a stale one that was edited is not removed either
    shorten(project)
    (out / "frames" / "side_04.png").write_bytes(b"retouched")
    result = export_project(project, out, overwrite=True)
    assert "frames/side_04.png" not in result.removed
    assert (out / "frames" / "side_04.png").read_bytes() == b"retouched"
    assert "frames/side_03.png" in result.removed


def test_a_linked_frames_folder_is_not_followed(project, tmp_path):
    out, elsewhere = tmp_path / "out", tmp_path / "elsewhere"
    elsewhere.mkdir()
    out.mkdir()
    (out / "frames").symlink_to(elsewhere, target_is_directory=True)
    with pytest.raises(ExportError, match=r"frames is a link.*never writes through links"):
        export_project(project, out)
    assert not any(elsewhere.iterdir())
    assert [p.name for p in out.iterdir()] == ["frames"]


def test_a_linked_manifest_entry_is_neither_followed_nor_its_target_deleted(project, tmp_path):
    out, precious = tmp_path / "out", tmp_path / "precious.png"
    export_project(project, out)
    precious.write_bytes(b"keep me")
    (out / "frames" / "side_04.png").unlink()
    (out / "frames" / "side_04.png").symlink_to(precious)
    (out / "player.html").unlink()
    (out / "player.html").symlink_to(precious)
    with pytest.raises(ExportError, match="player.html"):  # a link in the way: refused
        export_project(project, out)
    shorten(project)
    result = export_project(project, out, overwrite=True)  # replaces the link itself
    assert precious.read_bytes() == b"keep me"
    assert not (out / "player.html").is_symlink() and (out / "player.html").stat().st_size > 100
    assert (out / "frames" / "side_04.png").is_symlink()  # stale, but a link: left alone
    assert "frames/side_04.png" not in result.removed


def test_exporting_into_the_project_folder_is_refused(project, tmp_path):
    folder = save_project(project, tmp_path / "p.herd")
    before = tree(folder)
    for out in (folder, folder / "masks", folder / "new" / "deeper"):
        with pytest.raises(ExportError, match="inside the project folder"):
            export_project(project, out)
    assert tree(folder) == before


@pytest.mark.parametrize(
    "manifest",
    [
        '{"files": ["a\\u0000b", "/etc/passwd", "../x", "frames/../../y", 7, null]}',
        "[" * 100000 + "]" * 100000,
        '{"files": "sprites.png"}',
        '{"files": [' + "9" * 5000 + "]}",
        "\xff\xfe not json",
    ],
    ids=["hostile entries", "nested 100000 deep", "files not a list", "huge number", "binary"],
)
def test_a_damaged_manifest_lists_nothing(project, tmp_path, manifest):
    out = tmp_path / "out"
    out.mkdir()
    (tmp_path / "x").write_text("outside")
    (out / MANIFEST).write_bytes(manifest.encode("utf-8", "surrogateescape"))
    result = export_project(project, out)
    assert result.removed == ()
    assert (tmp_path / "x").read_text() == "outside"
    assert json.loads((out / MANIFEST).read_text())["files"] == sorted(result.files)


def test_leftover_temporary_folders_are_removed_by_the_next_export(project, tmp_path):
    out = tmp_path / "out"
    export_project(project, out)
    (out / f"{TEMP_PREFIX}export-dead").mkdir()
    (out / f"{TEMP_PREFIX}export-dead" / "new").mkdir()
    (out / f"{TEMP_PREFIX}abc.part").write_bytes(b"half")
    export_project(project, out)
    assert not [p for p in out.iterdir() if p.name.startswith(TEMP_PREFIX)]


EXPORTER = textwrap.dedent(
    """
    import os, sys
    sys.path[:0] = [sys.argv[1], os.path.dirname(sys.argv[1])]
    from pathlib import Path
    from factories.export_synth import synthetic_project
    from herdstudio.core.export.folder import export_project

    photos, out, warm = Path(sys.argv[2]), Path(sys.argv[3]), Path(sys.argv[4])
    views = [(("side", 5, "half"),), (("side", 4, "half"),)]
    projects = [synthetic_project(photos / str(k), views=v, seed=k) for k, v in enumerate(views)]
    export_project(projects[0], warm)
    print("ready", flush=True)
    for line in sys.stdin:
        command, *args = line.split()
        if command == "go":
            pid = os.fork()
            if pid == 0:
                k = int(args[0])
                while True:
                    export_project(projects[k % 2], out)
                    k += 1
            print(pid, flush=True)
        elif command == "reap":
            os.waitpid(int(args[0]), 0)
            print("reaped", flush=True)
    """
)


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs POSIX fork and SIGKILL")
def test_sigkilled_exports_leave_old_or_new_files_and_no_leftovers(tmp_path):
    photos, out = tmp_path / "photos", tmp_path / "out"
    views = [(("side", 5, "half"),), (("side", 4, "half"),)]
    projects = [synthetic_project(photos / str(k), views=v, seed=k) for k, v in enumerate(views)]
    versions: dict[str, set[bytes]] = {}
    for k, p in enumerate(projects):
        ref = tmp_path / f"ref{k}"
        started = time.perf_counter()
        export_project(p, ref)
        export_time = time.perf_counter() - started
        for rel, data in tree(ref).items():
            if rel != MANIFEST:
                versions.setdefault(rel, set()).add(data)
    export_project(projects[0], out)
    helper = subprocess.Popen(
        [sys.executable, "-c", EXPORTER, str(Path(__file__).parent.parent), str(photos)]
        + [str(out), str(tmp_path / "warm")],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )

    def ask(line: str | None) -> str:
        if line is not None:
            helper.stdin.write(line + "\n")
            helper.stdin.flush()
        return helper.stdout.readline().strip()

    rng = np.random.default_rng(14)
    mid_export = 0
    try:
        assert ask(None) == "ready"
        for kill in range(20):
            pid = int(ask(f"go {kill}"))
            time.sleep(rng.uniform(0.0, 2.5 * export_time))
            os.kill(pid, signal.SIGKILL)
            assert ask(f"reap {pid}") == "reaped"
            left = [p.name for p in out.iterdir() if p.name.startswith(TEMP_PREFIX)]
            mid_export += bool(left)
            for rel, data in tree(out).items():
                if rel.startswith(TEMP_PREFIX) or rel == MANIFEST:
                    continue
                assert data in versions[rel], f"kill {kill}: {rel} is neither old nor new"
            export_project(projects[kill % 2], out)  # no --overwrite: all files are known
            assert not [p for p in out.iterdir() if p.name.startswith(TEMP_PREFIX)]
    finally:
        helper.stdin.close()
        helper.wait(timeout=20)
        helper.stdout.close()
    assert mid_export > 0  # some kills landed while a temporary folder existed

"""Export timing: sprites, sheet and every format, against writing bare PNG frames.

Baseline (same run): cutting each snapshot's bbox out of the photo and saving it as a
PNG with Pillow, with no alignment, sheet or preview: the least any exporter does.
Cases: a synthetic two-view herd (sizes from --size), and the README's example
(examples/muybridge-gallop, copied to a temporary folder) when it is there.

    nice python benchmarks/export_bench.py [--frames 12] [--size 60] [--repeat 3]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from PIL import Image

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tests"))

from factories.export_synth import synthetic_project  # noqa: E402

from herdstudio.core.animate.playback import Playback  # noqa: E402
from herdstudio.core.animate.sprites import build_sprites  # noqa: E402
from herdstudio.core.export.folder import FORMATS, export_project  # noqa: E402
from herdstudio.core.project.disk.imageio import load_image  # noqa: E402
from herdstudio.core.project.model import Project  # noqa: E402


def best(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def baseline(project: Project, out: Path) -> None:
    """Bare cut-outs saved as PNGs: no alignment, sheet or previews."""
    out.mkdir(parents=True, exist_ok=True)
    for view in project.views:
        photo = load_image(project.image_path(view))
        for snap in project.snapshots_of(view):
            x, y, w, h = snap.bbox
            crop = photo[max(y, 0) : y + h, max(x, 0) : x + w, :3]
            alpha = snap.mask[: crop.shape[0], : crop.shape[1]].astype(np.uint8) * 255
            Image.fromarray(np.dstack([crop, alpha])).save(out / f"{snap.id}.png")


def case(name: str, project: Project, work: Path, repeat: int) -> list[tuple[str, str, float]]:
    rows = [
        (name, "baseline: bare PNG cut-outs", best(lambda: baseline(project, work / "b"), repeat))
    ]
    views = [v for v in project.views if v in project.cycles]
    frames = sum(len(project.cycles[v].order) for v in views)
    rows.append(
        (
            name,
            f"sprites ({frames} frames)",
            best(lambda: [build_sprites(project, v) for v in views], repeat),
        )
    )
    sets = {v: build_sprites(project, v) for v in views}
    for fmt in FORMATS:
        rows.append(
            (
                name,
                f"format {fmt}",
                best(
                    lambda f=fmt: export_project(
                        project, work / "f", formats=[f], sprite_sets=sets
                    ),
                    repeat,
                ),
            )
        )
    rows.append(
        (
            name,
            "export, all formats (incl. building sprites)",
            best(lambda: export_project(project, work / "a"), repeat),
        )
    )
    for method in ("dissolve", "morph"):
        rows.append(
            (
                name,
                f"export, all formats, 1 {method} in-between",
                best(
                    lambda m=method: export_project(
                        project, work / m, sprite_sets=sets, inbetween=m
                    ),
                    1,
                ),
            )
        )
    pb = Playback.from_project(project)
    canvas = " + ".join(f"{sets[v].size[0]}x{sets[v].size[1]}" for v in views)
    rows.append((name, f"(canvas {canvas}, period {pb.period:.2f} s)", float("nan")))
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=12)
    parser.add_argument("--size", type=float, default=60.0, help="animal size scale (px)")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        views = (("side", args.frames, "half"), ("top", args.frames - 2, "full"))
        sizes = (0.8 * args.size, 1.2 * args.size)
        project = synthetic_project(work / "synthetic", views=views, sizes=sizes)
        rows += case("synthetic", project, work / "s", args.repeat)
        example = REPO / "examples" / "muybridge-gallop"
        if (example / "project.json").is_file():
            from herdstudio.core.pipeline import run_pipeline
            from herdstudio.core.project.disk.io import load_project

            shutil.copytree(example, work / "gallop")
            gallop = load_project(work / "gallop")
            start = time.perf_counter()
            report = run_pipeline(gallop)
            rows.append(
                ("gallop", "herdstudio run (pipeline, first run)", time.perf_counter() - start)
            )
            start = time.perf_counter()
            run_pipeline(load_project(work / "gallop"))
            rows.append(
                ("gallop", "herdstudio run (pipeline, second run)", time.perf_counter() - start)
            )
            del report
            rows += case("gallop", gallop, work / "g", args.repeat)
    print(f"{'case':<10} {'what':<48} {'seconds':>8}")
    for name, what, seconds in rows:
        value = "" if seconds != seconds else f"{seconds:8.3f}"
        print(f"{name:<10} {what:<48} {value:>8}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

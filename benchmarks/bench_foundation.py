"""Foundation benchmarks: loading very large photos, saving and loading projects.

Run: ``nice python benchmarks/bench_foundation.py`` (writes its inputs to a temp folder).

Each photo load runs in a fresh process so that its peak memory (``VmHWM``, Linux) is its
own; the baseline is the naive way (``np.asarray(Image.open(path).convert("RGB"))``).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

LOADERS = {
    "herdstudio load_image": (
        "from herdstudio.core.project.disk.imageio import load_image; image = load_image(path)"
    ),
    "baseline PIL full decode": (
        "from PIL import Image; Image.MAX_IMAGE_PIXELS = None\n"
        "image = np.asarray(Image.open(path).convert('RGB'))"
    ),
}


def make_photo(path: Path, width: int, height: int) -> None:
    """A smooth colour photo (compresses well, so the files stay small)."""
    x = np.linspace(0, 255, width, dtype=np.float32)
    y = np.linspace(0, 255, height, dtype=np.float32)[:, None]
    image = np.empty((height, width, 3), np.uint8)
    image[..., 0] = x
    image[..., 1] = y
    image[..., 2] = (x + y) / 2
    params = [cv2.IMWRITE_PNG_COMPRESSION, 1] if path.suffix == ".png" else []
    cv2.imwrite(str(path), image, params)


def measure_load(path: Path, loader: str) -> tuple[float, float, tuple]:
    """(seconds, peak MB of the whole process, result shape) for one load in a fresh process."""
    code = "\n".join(
        [
            "import sys, time",
            "import numpy as np",
            "path = sys.argv[1]",
            "start = time.perf_counter()",
            LOADERS[loader],
            "elapsed = time.perf_counter() - start",
            "status = open('/proc/self/status').read().split('VmHWM:')[1].split()[0]",
            "peak = int(status) / 1024",
            "print(elapsed, peak, *image.shape)",
        ]
    )
    out = subprocess.run(
        [sys.executable, "-c", code, str(path)], capture_output=True, text=True, check=True
    ).stdout.split()
    return float(out[0]), float(out[1]), tuple(int(v) for v in out[2:])


def bench_photos(folder: Path) -> list[str]:
    rows = ["| photo | loader | seconds | peak RSS (MB) | result |", "|---|---|---|---|---|"]
    for suffix in (".jpg", ".png"):
        path = folder / f"photo_12000x8000{suffix}"
        make_photo(path, 12000, 8000)
        for loader in LOADERS:
            seconds, peak, shape = measure_load(path, loader)
            rows.append(
                f"| 12000x8000 {suffix} | {loader} | {seconds:.2f} | {peak:.0f} | "
                f"{'x'.join(map(str, shape))} |"
            )
        path.unlink()
    return rows


def bench_project(folder: Path, snapshots: int) -> list[str]:
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "core"))
    from factories.project_samples import sample_project, write_photos

    from herdstudio.core.project.disk.io import load_project, save_project

    photos = write_photos(folder / "photos")
    projects = [sample_project(photos, variant=v, snapshots=snapshots) for v in (0, 1)]
    times = {
        "first save": [],
        "save, all masks changed": [],
        "save, nothing changed": [],
        "load": [],
    }
    for run in range(5):
        target = folder / f"p{run}.herd"
        start = time.perf_counter()
        save_project(projects[0], target)
        times["first save"].append(time.perf_counter() - start)
        start = time.perf_counter()
        save_project(projects[1], target)
        times["save, all masks changed"].append(time.perf_counter() - start)
        start = time.perf_counter()
        save_project(projects[1], target)
        times["save, nothing changed"].append(time.perf_counter() - start)
        start = time.perf_counter()
        load_project(target)
        times["load"].append(time.perf_counter() - start)
    rows = [f"| project with {snapshots + 2} snapshots | median ms (5 runs) |", "|---|---|"]
    rows += [f"| {name} | {1000 * float(np.median(t)):.0f} |" for name, t in times.items()]
    return rows


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for line in bench_photos(folder) + [""] + bench_project(folder, 30):
            print(line)


if __name__ == "__main__":
    main()

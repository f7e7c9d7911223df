"""project.json's results read and written from the dataclass fields: speed against the
hand-written schema of the tree before (``BASE``, default ``/tmp/base-fresh``).

Run: ``nice python benchmarks/bench_result_codec.py [BASE]``. Each tree runs in its own
process (its own ``PYTHONPATH``) on the same synthetic project: one view, ``N`` snapshots,
a cycle, a heading and ``N`` fits of 20 joints; it times ``encode_project`` and
``decode_project`` (the document only: the files are stubs), best of 5, and checks that
both trees write the same document.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SIZES = (200, 2000)

SCRIPT = r"""
import json, sys, time
import numpy as np
from herdstudio.core.project.model import Cycle, Fit, Heading, Project, Snapshot, View
from herdstudio.core.project.schema import decode_project, encode_project

n = int(sys.argv[1])
project = Project()
project.views["side"] = View("side", "images/side.png")
mask = np.ones((4, 4), bool)
ids = [f"s{i:05d}" for i in range(n)]
for i, sid in enumerate(ids):
    project.snapshots[sid] = Snapshot(sid, "side", mask, (i % 900, 0, 4, 4))
project.cycles["side"] = Cycle("side", tuple(ids), "full", 1.5, {"Cs": 1.0, "Cu": 0.2, "Cd": 0.9},
                               (), (ids[0], ids[1]), "in")
project.headings["side"] = Heading("side", "left", dict.fromkeys(ids, "left"),
                                   dict.fromkeys(ids, 0.75), dict.fromkeys(ids, "d"), "h", 0.5)
pose = {f"j{j}": (1.0, 0.0, 0.0, 0.0) for j in range(20)}
for sid in ids:
    project.fits[sid] = Fit(sid, "quadruped", pose, {"tx": 1.0, "ty": 2.0, "scale": 3.0,
                            "flip": False}, 0.8, "f")
names = dict(image=lambda v: v.image, template=lambda v: v.template,
             mask=lambda s: f"masks/{s.id}.png", matrix=lambda v, d: f"results/{v}.npy")

class Files:
    def image_size(self, path, field): return (1000, 1000)
    def mask(self, path, field, shape): return mask
    def matrix(self, path, field, size): return np.zeros((size, size))
    def template(self, path, field): return None

def best(work):
    times = []
    for _ in range(5):
        start = time.perf_counter(); work(); times.append(time.perf_counter() - start)
    return min(times)

document = encode_project(project, **names)
encode = best(lambda: encode_project(project, **names))
decode = best(lambda: decode_project(document, Files(), "project.json"))
document.pop("herdstudio")
print(json.dumps({"encode": encode, "decode": decode, "document": document}))
"""


def measure(tree: Path, n: int) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(n)], env=env, capture_output=True, text=True
    )
    if out.returncode:
        raise SystemExit(out.stderr)
    return json.loads(out.stdout)


def main() -> None:
    base = Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/base-fresh")
    print("| snapshots | tree | encode (ms) | decode (ms) | same document |")
    print("|---|---|---|---|---|")
    for n in SIZES:
        old, new = measure(base, n), measure(REPO, n)
        same = "yes" if old["document"] == new["document"] else "NO"
        for name, row in (("baseline 9afeccc", old), ("result_codec", new)):
            encode, decode = 1000 * row["encode"], 1000 * row["decode"]
            print(f"| {n} | {name} | {encode:.1f} | {decode:.1f} | {same} |")


if __name__ == "__main__":
    main()

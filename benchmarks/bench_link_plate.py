"""The link on real data: Muybridge's plate 704 (examples/mastiff-two-views), re-indexed.

Frame k of the plate's front rows and of its rear rows is the same instant, so the true
link of the stored cycles is shift 0, forward. For each of the 12 shifts k and both
directions the rear cycle is re-indexed (started k frames later, and played backwards
for the reversed direction) and linked to the front one from the stored fits: a link is
right when it gives back the shift and direction that pair equal instants. Counted for
the shared method on the silhouettes (the default), on the fitted joints, and Eq. 8. The
shared method compares along ``linking_shared.compared_direction``: for these two level
oblique views, the body's forward axis (the limbs' stride), not the vertical.
The observables are computed once per view and permuted (what ``link_views`` computes
from the re-indexed cycle, without reading the masks 24 times).

    nice python benchmarks/bench_link_plate.py [--project FOLDER]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from herdstudio.core.pose import linking, linking_shared  # noqa: E402
from herdstudio.core.pose.link_step import _view_cycle  # noqa: E402
from herdstudio.core.project.disk.io import load_project  # noqa: E402

EXAMPLE = REPO / "examples" / "mastiff-two-views"


def reindexed(k: int, backwards: bool) -> np.ndarray:
    """Rear frame indices of the cycle started k later (backwards: played the other way)."""
    order = np.roll(np.arange(12), -k)
    return order[::-1] if backwards else order


def truth(order: np.ndarray) -> tuple[int, bool]:
    """The link pairing front frame i with the rear frame holding instant i."""
    where = np.argsort(order)  # where[i]: position of instant i in the re-indexed cycle
    forward = (where[1] - where[0]) % 12 == 1
    return (int(where[0]), not forward)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--project", type=Path, default=EXAMPLE, help="a copy of the example")
    project = load_project(parser.parse_args().project)
    front, rear = _view_cycle(project, "front"), _view_cycle(project, "rear")
    joints = [n for n in front.template.names if n in set(rear.template.names)]
    direction = linking_shared.compared_direction(front.axis, rear.axis)
    bones = [n for n in joints if linking._drawn(front.template, n)]
    values = {
        "shared, silhouettes (default)": [
            linking._silhouette_values(v, direction, bones) for v in (front, rear)
        ],
        "shared, fitted joints": [
            linking_shared.observables(v.template, v.poses, direction, joints, v.axis)
            for v in (front, rear)
        ],
    }
    quats = [linking._quaternions(v, joints) for v in (front, rear)]
    print(f"plate 704, axes {front.axis} / {rear.axis}, compared along {direction.round(3)}")
    print(
        f"{'method':32s} {'right':>6s} {'ambiguous':>9s} {'stored cycles: shift, dir, conf':>34s}"
    )
    for name in (*values, "Eq. 8 (report)"):
        right = ambiguous = 0
        first = None
        for k in range(12):
            for backwards in (False, True):
                order = reindexed(k, backwards)
                if name in values:
                    a, b = values[name]
                    result = linking.link_observables(a, b[order], direction=direction)
                else:
                    result = linking.link_cycles(quats[0], quats[1][order])
                right += (result.shift, result.reversed) == truth(order)
                ambiguous += result.ambiguous
                if k == 0 and not backwards:
                    first = result
        stored = f"{first.shift}, {'rev' if first.reversed else 'fwd'}, {first.confidence:.3f}"
        print(f"{name:32s} {right:>3d}/24 {ambiguous:>6d}/24 {stored:>34s}")


if __name__ == "__main__":
    main()

"""Motion-path optimizers: cost reached and time of default, random and annealing-xu.

Usage (from the repository root)::

    nice python benchmarks/bench_optimizer.py [--sizes 10 30 100]

Graphs: ``loop`` = distances of points on a noisy circle in 2-D (a gait-like snapshot
graph: its best full cycle visits most nodes), ``uniform`` = symmetric uniform random
weights (no structure: the hardest for a search). Each is ordered as a half and as a
full cycle. ``random`` draws as many paths as ``annealing-xu`` does (960,501, the
published schedule); both cost their paths in numpy batches. ``default`` is the
exhaustive search up to 10 nodes and the iterated local search above. ``best known`` is
the best of 3 long local-search runs (1000 kicks each, other seeds), a reference for
how far each method is from the optimum where it cannot be enumerated.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from herdstudio.core.motion_path import order_cycle


def graph(kind: str, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if kind == "uniform":
        a = rng.random((n, n))
        d = a + a.T
    else:
        t = np.sort(rng.random(n)) * 2 * np.pi
        points = np.column_stack([np.cos(t), np.sin(t)]) + 0.05 * rng.normal(size=(n, 2))
        d = np.linalg.norm(points[:, None] - points[None], axis=2)
    np.fill_diagonal(d, 0)
    return d


def timed(d: np.ndarray, **options) -> tuple[float, float]:
    start = time.perf_counter()
    result = order_cycle(d, rng=0, **options)
    return result.cost, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10, 30, 100])
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} cores (shared with other work)")
    print()
    print(
        "| N | graph | cycle | default | random | annealing-xu | best known | "
        "time ratio (fastest baseline / default) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for n in args.sizes:
        for kind in ("loop", "uniform"):
            d = graph(kind, n, seed=n)
            for cycle in ("half", "full"):
                default = timed(d, cycle=cycle)
                random = timed(d, cycle=cycle, method="random")
                xu = timed(d, cycle=cycle, method="annealing-xu")
                if n > 10:
                    long = [
                        order_cycle(d, cycle=cycle, method="local", budget=1000, rng=s).cost
                        for s in (11, 12, 13)
                    ]
                    best = min([*long, default[0], random[0], xu[0]])
                else:
                    best = order_cycle(d, cycle=cycle, method="exhaustive").cost
                ratio = min(random[1], xu[1]) / default[1]
                cells = [f"{c:.4f} ({s:.2f} s)" for c, s in (default, random, xu)]
                print(
                    f"| {n} | {kind} | {cycle} | " + " | ".join(cells) + f" | {best:.4f} | "
                    f"{ratio:.0f}x |",
                    flush=True,
                )


if __name__ == "__main__":
    main()

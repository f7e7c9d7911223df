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
how far each method is from the optimum where it cannot be enumerated. ``to reach`` is
the time the local search needs to reach the better baseline's cost: the shortest run
(0, 1, 2, 4, ... kicks) whose cost is no higher; below 11 nodes it is the exhaustive
search's time. The two ratios divide the faster baseline's time by the default's whole
run and by ``to reach``.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from herdstudio.core.order.path.motion import order_cycle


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


def time_to_reach(d: np.ndarray, cycle: str, target: float) -> float:
    """Seconds of the shortest local-search run (in kicks) that reaches ``target``."""
    if len(d) <= 10:
        return timed(d, cycle=cycle)[1]
    kicks = 0
    while True:
        cost, seconds = timed(d, cycle=cycle, method="local", budget=kicks)
        if cost <= target + 1e-12 or kicks > 4096:
            return seconds
        kicks = max(1, 2 * kicks)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10, 30, 100])
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} cores (shared with other work)")
    print()
    header = "| N | graph | cycle | default | random | annealing-xu | best known | to reach |"
    print(header + " ratio: whole run | ratio: to reach |")
    print("|---|---|---|---|---|---|---|---|---|---|")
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
                fastest = min(random[1], xu[1])
                reach = time_to_reach(d, cycle, min(random[0], xu[0]))
                cells = [f"{c:.4f} ({s:.2f} s)" for c, s in (default, random, xu)]
                row = f"| {n} | {kind} | {cycle} | " + " | ".join(cells) + f" | {best:.4f} | "
                row += f"{reach:.3f} s | {fastest / default[1]:.0f}x | {fastest / reach:.0f}x |"
                print(row, flush=True)


if __name__ == "__main__":
    main()

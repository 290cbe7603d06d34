"""Latency of predict_design with the model loaded, against FE brute force on the same grid.

    python benchmarks/design_selection.py [--model models/tpu95a] [--queries 20] [--fe-grid 41]

Prints the median, min and max wall time of one predict_design call (a chips can at 3 N and
random in-range objects and forces), the FE brute-force time of one query on fe_grid x fe_grid
designs on all cores, and the speed-up.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from surrogate.baselines import select_fe
from surrogate.select import load_selector_model, predict_design


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="models/tpu95a")
    parser.add_argument("--queries", type=int, default=20)
    parser.add_argument("--fe-grid", type=int, default=41)
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    args = parser.parse_args()
    net, meta = load_selector_model(args.model)
    rng = np.random.default_rng(0)
    queries = [
        (
            {"a1": float(rng.uniform(18, 48)), "a2": float(rng.uniform(18, 48)), "e2": float(rng.uniform(0.2, 1.4))},
            float(rng.uniform(1, 4.5)),
        )
        for _ in range(args.queries)
    ]
    predict_design(*queries[0], model=args.model)  # warm-up: first-call allocations
    times = []
    for obj, F in queries:
        t0 = time.perf_counter()
        predict_design(obj, F, model=args.model)
        times.append(time.perf_counter() - t0)
    ms = np.array(times) * 1e3
    fe = select_fe("chips_can", 3.0, meta=meta, grid=args.fe_grid, n_jobs=args.jobs)
    print(f"machine: {os.cpu_count()} cores; model {args.model}")
    print(
        f"predict_design, model loaded, {args.queries} queries: median {np.median(ms):.1f} ms, min {ms.min():.1f} "
        f"ms, max {ms.max():.1f} ms"
    )
    print(
        f"FE brute force, {args.fe_grid} x {args.fe_grid} designs, chips can at 3 N, {args.jobs} workers: "
        f"{fe['wall_time']:.1f} s"
    )
    print(f"speed-up: {fe['wall_time'] / (np.median(ms) / 1e3):.0f}x")


if __name__ == "__main__":
    main()

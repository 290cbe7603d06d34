"""Wall time of the FE core: simulate_grasp over Sobol-sampled cases, and solve_frame on a cantilever.

    python benchmarks/fe.py [--n 64] [--seed 0]

Prints the median, min and max wall time of one simulate_grasp call over designs (a, h) across the
design box, forces and objects of surrogate/conf/generate/default.yaml (the dataset's box), with
the fraction of cases by status, for the finger's frame model and for the classic centre-line frame
(the same cases, alternating, so that the ratio of medians is fair on a shared machine); then
solve_frame on a 50-element cantilever.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
from _cases import sobol_cases, stamped

from surrogate import FingerGeometry, FinRayDesign, Frame, Material, Superquadric, simulate_grasp, solve_frame


def bench_grasp(n: int, seed: int) -> dict:
    cases = sobol_cases(n, seed)
    models = {
        "frame model (joints, shear, strip)": FingerGeometry(),
        "classic centre-line frame": FingerGeometry().classic(),
    }
    for g in models.values():
        simulate_grasp(FinRayDesign(0.8, 10), Superquadric(30, 30, 1.0), 2.0, geometry=g)  # warm caches and imports
    runs: dict[str, list] = {name: [] for name in models}
    for c in cases:
        for name, g in models.items():
            runs[name].append(
                simulate_grasp(
                    FinRayDesign(c["a"], c["h"]), Superquadric(c["a1"], c["a2"], c["e2"]), c["F"], geometry=g
                )
            )
    medians, table = {}, {}
    for name, results in runs.items():
        ms = np.array([r.wall_time for r in results]) * 1e3
        statuses = [r.status for r in results]
        iters = [r.iterations for r in results]
        medians[name] = np.median(ms)
        table[name] = {
            "median_ms": float(np.median(ms)),
            "mean_ms": float(ms.mean()),
            "min_ms": float(ms.min()),
            "max_ms": float(ms.max()),
            "evaluations_median": float(np.median(iters)),
            **{s: statuses.count(s) / n for s in ("ok", "overshot", "failed")},
        }
        print(f"simulate_grasp over {n} Sobol cases (seed {seed}), {name}:")
        print(
            f"  wall time per case: median {np.median(ms):.1f} ms, min {ms.min():.1f} ms, max {ms.max():.1f} ms, "
            f"mean {ms.mean():.1f} ms"
        )
        print(f"  Newton evaluations: median {int(np.median(iters))}, max {max(iters)}")
        for status in ("ok", "overshot", "failed"):
            print(f"  {status:9s} {statuses.count(status) / n:6.1%}")
        for i in np.argsort(ms)[-3:][::-1]:
            print("  slowest:", {k: round(v, 3) for k, v in cases[i].items()}, f"{ms[i]:.0f} ms", statuses[i])
    model, classic = medians.values()
    print(f"median time, frame model / classic frame: {model / classic:.2f}")
    return {"n": n, "seed": seed, "models": table, "median_ratio": float(model / classic)}


def bench_cantilever(repeats: int = 30) -> float:
    L, t, b, ne = 100.0, 1.0, 10.0, 50
    mat = Material("steel-like", E=1000.0, nu=0.3, yield_strength=1e9, breaking_strength=1e9)
    nodes = np.column_stack([np.linspace(0, L, ne + 1), np.zeros(ne + 1)])
    elements = np.column_stack([np.arange(ne), np.arange(1, ne + 1)])
    frame = Frame(nodes, elements, np.full(ne, t), b, front=np.arange(ne + 1), base=np.array([0]))
    EI = mat.E * b * t**3 / 12
    loads = np.zeros((ne + 1, 3))
    loads[-1, 1] = 2.0 * EI / L**2  # alpha = P L^2 / EI = 2
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        solve_frame(frame, mat, loads, steps=4)
        times.append(time.perf_counter() - t0)
    ms = np.array(times[1:]) * 1e3
    print(f"solve_frame, 50-element cantilever, PL^2/EI = 2, 4 load steps ({repeats - 1} runs):")
    print(f"  median {np.median(ms):.2f} ms, min {ms.min():.2f} ms, max {ms.max():.2f} ms")
    return float(np.median(ms))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=64, help="number of Sobol cases (default 64)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", default="reports/benchmarks/fe.json", help="where to write the figures")
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} cores; one process, one core busy")
    out = bench_grasp(args.n, args.seed)
    out["cantilever_median_ms"] = bench_cantilever()
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(stamped(out), indent=2))
    print(f"figures written to {args.json}")


if __name__ == "__main__":
    main()

"""Where an FE trace spends its time: cProfile over a representative batch of dataset cases.

    python benchmarks/profile_fe.py [--cases 32] [--top 12]

Traces `--cases` Sobol cases of the dataset's box the way the generator does (the experiment's
forces per case, spread over the force range, and the capacity probe up to the ceiling), under
cProfile, and prints the functions that take the most time of their own, with their share of the
total, calls and time per call, and the Newton evaluations per trace. Writes
reports/benchmarks/profile_fe.json.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import time
from pathlib import Path

import numpy as np
from _cases import BOX, FORCES_PER_CASE, PROBE, case_forces, sobol_cases, stamped

from surrogate import FinRayDesign, Superquadric, simulate_forces, simulate_grasp


def batch(cases: list[dict]) -> list[int]:
    evaluations = []
    for c in cases:
        design, obj = FinRayDesign(c["a"], c["h"]), Superquadric(c["a1"], c["a2"], c["e2"])
        rows = simulate_forces(design, obj, case_forces(c), probe_force=PROBE * BOX["F"][1])
        evaluations.append(rows[0].iterations)
    return evaluations


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=32)
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--top", type=int, default=12)
    parser.add_argument("--json", default="reports/benchmarks/profile_fe.json")
    args = parser.parse_args()
    cases = sobol_cases(args.cases, args.seed)
    simulate_grasp(FinRayDesign(0.8, 10), Superquadric(30, 30, 1.0), 2.0)  # compile / load numba kernels
    profiler = cProfile.Profile()
    start = time.perf_counter()
    profiler.enable()
    evaluations = batch(cases)
    profiler.disable()
    wall = time.perf_counter() - start
    stats = pstats.Stats(profiler)
    total = sum(v[2] for v in stats.stats.values())  # own time summed over every function
    rows = sorted(stats.stats.items(), key=lambda kv: kv[1][2], reverse=True)[: args.top]
    table = []
    for (file, line, name), (_, calls, own, _cum, _) in rows:
        where = f"{Path(file).parent.name}/{Path(file).name}:{name}" if line else name
        table.append({"function": where, "share": own / total, "calls": calls, "us_per_call": 1e6 * own / calls})
    print(
        f"{args.cases} cases x {FORCES_PER_CASE} forces, probe to {PROBE * BOX['F'][1]:.3g} N: {wall:.2f} s under "
        f"cProfile; Newton evaluations per trace: median {np.median(evaluations):.0f}, mean {np.mean(evaluations):.0f}"
    )
    print(f"  {'own time':>8}  {'calls':>7}  {'us/call':>8}  function")
    for r in table:
        print(f"  {r['share']:8.1%}  {r['calls']:7d}  {r['us_per_call']:8.1f}  {r['function']}")
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(
        json.dumps(
            stamped({"cases": args.cases, "forces_per_case": FORCES_PER_CASE, "evaluations": evaluations, "top": table})
        )
    )
    print(f"figures written to {args.json}")


if __name__ == "__main__":
    main()

"""What the refined frame changes: deflection, capacity and chosen design, against the classic frame.

    python benchmarks/frame_models.py [--n 128] [--seed 1] [--grid-a 13] [--grid-h 14] [--jobs 2]

The same Sobol cases (designs, forces and objects of the dataset's box, each probed up to the
dataset's capacity ceiling, 1.5 x the top of the force range) are pressed with the classic
centre-line frame, with each refinement alone (rigid joint zones, Timoshenko shear, the wide-strip
law) and with all three (the default). Prints the
median ratio to the classic frame of the base travel and of the capacity (where both measured it)
and the share of cases whose status changed; then the FE optimum of the paper's three cases on a
grid over the design box with the classic frame and with the default one.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
from pathlib import Path

import numpy as np
from _cases import BOX, PROBE, sobol_cases, stamped

from surrogate import FingerGeometry, FinRayDesign, Superquadric, simulate_grasp
from surrogate.baselines import fe_quality_map
from surrogate.materials import TPU95A
from surrogate.objects import load_library

PAPER_CASES = (("juice_bottle", 2.0), ("chips_can", 3.0), ("toothpaste_box", 3.0))


def models() -> dict[str, FingerGeometry]:
    g = FingerGeometry()
    classic = g.classic()
    return {
        "classic": classic,
        "joints only": dataclasses.replace(classic, joints=True),
        "shear only": dataclasses.replace(classic, shear=True),
        "strip law only": dataclasses.replace(classic, strip=True),
        "all three (default)": g,
    }


def compare_cases(n: int, seed: int) -> list[dict]:
    cases = sobol_cases(n, seed)
    runs = {
        name: [
            simulate_grasp(
                FinRayDesign(c["a"], c["h"]),
                Superquadric(c["a1"], c["a2"], c["e2"]),
                c["F"],
                geometry=g,
                probe_force=PROBE * BOX["F"][1],
            )
            for c in cases
        ]
        for name, g in models().items()
    }
    base = runs["classic"]
    ceiling = PROBE * BOX["F"][1]
    print(f"{n} Sobol cases (seed {seed}), probed to {ceiling:g} N; ratios to the classic frame, medians:")
    print(f"{'model':22s} {'base travel':>11s} {'capacity':>9s} {'(cases)':>8s} {'status changed':>15s} {'failed':>7s}")
    table = []
    for name, results in runs.items():
        both_ok = [
            (r.base_displacement, b.base_displacement) for r, b in zip(results, base) if r.status == b.status == "ok"
        ]
        travel = np.median([x / y for x, y in both_ok]) if both_ok else float("nan")
        caps = [(r.capacity, b.capacity) for r, b in zip(results, base) if r.capacity_exact and b.capacity_exact]
        capacity = np.median([x / y for x, y in caps]) if caps else float("nan")
        changed = np.mean([r.status != b.status for r, b in zip(results, base)])
        failed = np.mean([r.status == "failed" for r in results])
        print(f"{name:22s} {travel:11.3f} {capacity:9.3f} {len(caps):8d} {changed:15.1%} {failed:7.1%}")
        table.append(
            {
                "model": name,
                "travel_ratio": float(travel),
                "capacity_ratio": float(capacity),
                "capacity_cases": len(caps),
                "status_changed": float(changed),
                "failed": float(failed),
            }
        )
    return table


def compare_optima(grid_a: int, grid_h: int, jobs: int) -> list[dict]:
    library = load_library()
    a_values = np.linspace(*BOX["a"], grid_a)
    h_values = np.linspace(*BOX["h"], grid_h)
    print(
        f"FE optimum of the paper's cases on a {grid_a} x {grid_h} grid over a {list(BOX['a'])}, h {list(BOX['h'])} mm:"
    )
    table = []
    for name, F in PAPER_CASES:
        line = [f"  {name:15s} {F:g} N:"]
        for label, g in (("classic", FingerGeometry().classic()), ("default", FingerGeometry())):
            q = fe_quality_map(
                library[name], F, a_values, h_values, material=TPU95A, geometry=g, grasp={}, n_jobs=jobs, progress=False
            )
            i, j = np.unravel_index(int(np.argmax(q)), q.shape)
            line.append(f"{label} a = {a_values[i]:.2f}, h = {h_values[j]:.1f} (w_G {q[i, j]:.3f})")
            table.append(
                {
                    "object": name,
                    "F": F,
                    "frame": label,
                    "a": float(a_values[i]),
                    "h": float(h_values[j]),
                    "quality": float(q[i, j]),
                }
            )
        print(" ".join(line[:1]) + " " + "; ".join(line[1:]))
    return table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=128)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--grid-a", type=int, default=13)
    parser.add_argument("--grid-h", type=int, default=14)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--json", default="reports/benchmarks/frame_models.json", help="where to write the figures")
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} cores")
    out = {
        "n": args.n,
        "seed": args.seed,
        "cases": compare_cases(args.n, args.seed),
        "optima": compare_optima(args.grid_a, args.grid_h, args.jobs),
    }
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(stamped(out), indent=2))
    print(f"figures written to {args.json}")


if __name__ == "__main__":
    main()

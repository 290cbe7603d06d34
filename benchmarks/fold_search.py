"""The capacity against the closing curve itself, over dataset cases whose finger collapses in the force range.

    python benchmarks/fold_search.py [--cases 64] [--seed 3] [--step 0.02]

Traces `--cases` Sobol cases of the dataset's box as the generator does (the experiment's forces per
case, the capacity probe), and for each one that meets a limit point below its highest force, marches
the closing curve F(delta) with the closing held (`surrogate.fe._fold.closing_curve`, on the path's
contact law, on which the capacity is measured) from the last state before the limit, in steps of
`--step` mm, over the top. Prints the capacity's error against the curve's top (median, largest, how
many beyond the trace's resolution of 0.2%), and writes reports/benchmarks/fold_search.json.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from _cases import BOX, PROBE, case_forces, sobol_cases, stamped

from surrogate import FinRayDesign, Superquadric, simulate_forces
from surrogate.fe._fold import closing_curve
from surrogate.simulate import closing_newton

RESOLUTION = 2e-3  # the trace's: a top closer than this fraction ends it (fe._path.Trace.resolution)


def against_curve(case: dict, step: float) -> dict | None:
    """The case's capacity and its closing curve's top, N; None where no limit point lies below its highest force."""
    forces = case_forces(case)
    design, obj = FinRayDesign(case["a"], case["h"]), Superquadric(case["a1"], case["a2"], case["e2"])
    rows = simulate_forces(design, obj, forces, probe_force=PROBE * BOX["F"][1], keep_state=True)
    over = [r for r in rows if r.status == "overshot" and "limit point" in r.reason]
    if not over:
        return None
    last = over[0]  # every force past the limit holds the last state before it
    solver = closing_newton(design, obj, float(np.max(forces)), path_law=True)
    u, delta = last.state.displacements.reshape(-1), last.base_displacement
    tol, cap = 1e-8 * last.capacity, 2.0 * last.capacity / solver.contact.penalty  # as the trace's Newton
    try:
        curve = closing_curve(solver, u, delta, tol, cap, step)
    except ArithmeticError as err:
        return {"case": case, "capacity": last.capacity, "top": None, "why": str(err)}
    return {"case": case, "capacity": last.capacity, "top": float(curve[:, 1].max()), "evaluations": last.iterations}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=64)
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--step", type=float, default=0.02)
    parser.add_argument("--json", default="reports/benchmarks/fold_search.json")
    args = parser.parse_args()
    found = [c for c in (against_curve(case, args.step) for case in sobol_cases(args.cases, args.seed)) if c]
    marched = [c for c in found if c["top"] is not None]
    error = np.array([c["capacity"] / c["top"] - 1 for c in marched])
    summary = {
        "cases": args.cases,
        "seed": args.seed,
        "step_mm": args.step,
        "limit_points": len(found),
        "marched": len(marched),
        "median_abs_error": float(np.median(np.abs(error))),
        "largest_error": float(error[np.argmax(np.abs(error))]),
        "beyond_resolution": int(np.sum(np.abs(error) > RESOLUTION)),
        "below": int(np.sum(error < -RESOLUTION)),
    }
    print(
        f"{len(found)} of {args.cases} cases (seed {args.seed}) meet a limit point below their highest force; "
        f"{len(marched)} closing curves marched over the top in {args.step:g} mm steps"
    )
    print(
        f"  capacity / top of the curve - 1: median |error| {summary['median_abs_error']:.1e}, largest "
        f"{summary['largest_error']:+.2%}; beyond the resolution ({RESOLUTION:.1%}): {summary['beyond_resolution']} "
        f"({summary['below']} below the top)"
    )
    for c in found:
        if c["top"] is None or abs(c["capacity"] / c["top"] - 1) > RESOLUTION:
            shown = {k: round(v, 3) for k, v in c["case"].items()}
            print("  ", shown, f"capacity {c['capacity']:.4f} N, top {c['top'] or c['why']}")
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(stamped({**summary, "details": found}), default=float))
    print(f"figures written to {args.json}")


if __name__ == "__main__":
    main()

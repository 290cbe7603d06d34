"""The surrogate's design trade-offs against the FE's, on held-out queries.

    python benchmarks/pareto.py [--queries 8] [--json reports/benchmarks/pareto.json]

For each of the evaluation's held-out queries (object and force; the FE truth of
benchmarks/_pareto_truth.py, computed when missing):
- front: the hypervolume of `pareto_designs`' front (quality up, margin up, stress ratio down; its
  designs re-evaluated by the FE, those that hold) over that of the FE's front on the 41 x 41 grid,
  from the reference (w_G 0, margin 1, stress ratio 1), and the latency of one front;
- constraints: `predict_design` with max_stress = the median max stress of the FE-feasible designs
  and margin >= 1.3, and whether the FE of its choice meets both;
- band: `predict_design` over the force band (0.7 F, 1.3 F), and the FE worst-case quality of its
  choice over the band against the best worst case on the FE grid.
Prints one line per query and the medians; writes the JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from _cases import stamped
from _pareto_truth import queries, truth

from surrogate import FinRayDesign, simulate_forces
from surrogate.objects import Superquadric
from surrogate.pareto import fe_objectives, hypervolume, non_dominated, pareto_designs
from surrogate.queries import physics
from surrogate.select import NoFeasibleDesign, capacity_ceiling, load_selector_model, predict_design

REFERENCE = np.array([0.0, 1.0, -1.0])  # w_G, margin, -stress ratio: a design that holds, at yield
MARGIN = 1.3


def _fe(args: tuple) -> dict:
    return fe_objectives(*args)


def _signed(quality, margin, stress) -> np.ndarray:
    return np.column_stack([quality, margin, -np.asarray(stress)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=8)
    parser.add_argument("--model", default="models/tpu95a")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    parser.add_argument("--json", default="reports/benchmarks/pareto.json")
    args = parser.parse_args()
    _, meta = load_selector_model(args.model)
    ceiling, yield_strength = capacity_ceiling(meta), float(meta["material"]["yield_strength"])
    material, geometry, grasp = physics(meta)
    rows = []
    for q in queries(args.queries):
        obj, F = Superquadric(q["a1"], q["a2"], q["e2"]), float(q["F"])
        t = truth(q, meta, n_jobs=args.jobs)
        forces = t["forces"]
        at = int(np.argmin(np.abs(forces - F)))
        ok = t["status"][..., at] == "ok"
        margin = np.minimum(t["capacity"][ok], ceiling) / F
        grid_values = _signed(t["quality"][..., at][ok], margin, t["max_stress"][..., at][ok] / yield_strength)
        hv_fe = hypervolume(grid_values[non_dominated(grid_values)], REFERENCE)

        pareto_designs(obj, F, model=args.model)  # warm-up
        t0 = time.perf_counter()
        front = pareto_designs(obj, F, model=args.model)
        latency = time.perf_counter() - t0
        jobs = [(float(a), float(h), obj, F, meta, ceiling) for a, h in zip(front.a, front.h)]
        with ProcessPoolExecutor(args.jobs) as pool:
            checked = list(pool.map(_fe, jobs, chunksize=8))
        held = [c for c in checked if c["status"] == "ok"]
        sur_values = _signed([c["quality"] for c in held], [c["margin"] for c in held], [c["stress"] for c in held])
        hv_sur = hypervolume(sur_values, REFERENCE) if held else 0.0

        limit = float(np.median(t["max_stress"][..., at][ok]))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            try:
                c = predict_design(obj, F, model=args.model, constraints={"max_stress": limit, "margin": MARGIN})
                fe_c = fe_objectives(c.a, c.h, obj, F, meta, ceiling)
                met = fe_c["status"] == "ok" and fe_c["stress"] * yield_strength <= limit and fe_c["margin"] >= MARGIN
                constrained = {"a": c.a, "h": c.h, "met": bool(met), "fe": fe_c}
            except NoFeasibleDesign as err:
                constrained = {"a": None, "h": None, "met": None, "error": str(err)}
            lo, hi = (float(v) for v in t["band"])
            in_band = (forces >= lo - 1e-9) & (forces <= hi + 1e-9)
            band_points = np.linspace(lo, hi, 5)
            worst_grid = np.where(t["status"] == "ok", t["quality"], 0.0)[..., in_band].min(-1)
            best_worst = float(worst_grid.max())
            b = predict_design(obj, (lo, hi), model=args.model)
        band_rows = simulate_forces(
            FinRayDesign(b.a, b.h), obj, band_points.tolist(), material=material, geometry=geometry, **grasp
        )
        chosen_worst = min(r.quality if r.status == "ok" else 0.0 for r in band_rows)
        row = {
            "query": q,
            "front_size": len(front),
            "front_held": len(held),
            "hv_ratio": hv_sur / hv_fe if hv_fe > 0 else float("nan"),
            "latency_ms": latency * 1e3,
            "constraint": {"max_stress": limit, "margin": MARGIN, **constrained},
            "band": {
                "low": lo,
                "high": hi,
                "a": b.a,
                "h": b.h,
                "fe_statuses": [r.status for r in band_rows],
                "fe_worst": chosen_worst,
                "fe_grid_best_worst": best_worst,
                "shortfall": (best_worst - chosen_worst) / best_worst if best_worst > 0 else 0.0,
            },
        }
        rows.append(row)
        print(
            f"{q['name']}: F {F:.2f} N; front {len(front)} designs ({len(held)} hold), hypervolume "
            f"{row['hv_ratio']:.1%} of the FE grid's, {row['latency_ms']:.0f} ms; constraints (stress <= {limit:.2f} "
            f"MPa, margin >= {MARGIN}) met: {constrained['met']}; band {lo:.2f}-{hi:.2f} N: worst w_G "
            f"{chosen_worst:.4f} vs {best_worst:.4f} ({row['band']['shortfall']:.2%} short)",
            flush=True,
        )
    met = [r["constraint"]["met"] for r in rows if r["constraint"]["met"] is not None]
    summary = {
        "n_queries": len(rows),
        "median_hv_ratio": float(np.median([r["hv_ratio"] for r in rows])),
        "min_hv_ratio": float(np.min([r["hv_ratio"] for r in rows])),
        "median_latency_ms": float(np.median([r["latency_ms"] for r in rows])),
        "constraints_met": f"{sum(met)} of {len(met)}",
        "constraints_met_share": float(np.mean(met)) if met else float("nan"),
        "median_band_shortfall": float(np.median([r["band"]["shortfall"] for r in rows])),
    }
    print(json.dumps(summary, indent=2))
    path = Path(args.json)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(stamped({"summary": summary, "queries": rows}, [args.model]), indent=2, default=float))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()

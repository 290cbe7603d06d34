"""predict_design's search settings (the screen's grid, the refinement's local screens) on the
validation queries that `surrogate.evaluate` draws, not the test queries the figures use.

    python -m surrogate.evaluate +experiment=tpu95a evaluate.split=val   # the queries and FE optima
    python benchmarks/search_settings.py [--queries reports/tpu95a/selection_val.json]
        [--models models/tpu95a models/tpu95a_active] [--grids 15 21 29] [--refine 0 8]

For every model and (grid, refine_steps), each query's choice is simulated by the FE and its regret
taken against the query's FE optimum; prints the median, 95th percentile and mean regret, the
choices that collapse, and the median search time, and writes them to a JSON.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from _cases import write_figures
from _regrets import choice_regrets, require_models


def scores(model: str, queries: list[dict], grid: int, refine_steps: int) -> dict:
    """The model's regrets on the queries with these search settings."""
    return {"model": model, "grid": grid, "refine_steps": refine_steps} | choice_regrets(
        model, queries, grid=grid, refine_steps=refine_steps
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", default="reports/tpu95a/selection_val.json")
    parser.add_argument("--models", nargs="+", default=["models/tpu95a", "models/tpu95a_active"])
    parser.add_argument("--grids", type=int, nargs="+", default=[15, 21, 29])
    parser.add_argument("--refine", type=int, nargs="+", default=[0, 8], help="refine_steps values")
    parser.add_argument("--json", default="reports/benchmarks/search_settings.json")
    args = parser.parse_args()
    path = Path(args.queries)
    if not path.exists():
        raise SystemExit(f"{path} is missing: run python -m surrogate.evaluate +experiment=tpu95a evaluate.split=val")
    require_models(args.models)
    queries = json.loads(path.read_text())["queries"]
    print(f"{len(queries)} queries from {path}")
    head = ("grid", "refine", "median", "p95", "mean", "collapse", "ms")
    print(f"{'model':24s} " + " ".join(f"{h:>7s}" for h in head))
    rows = []
    start = time.perf_counter()
    for model in args.models:
        for grid in args.grids:
            for steps in args.refine:
                s = scores(model, queries, grid, steps)
                rows.append(s)
                print(
                    f"{model:24s} {grid:7d} {steps:7d} {100 * s['median_regret']:6.2f}% {100 * s['p95_regret']:6.2f}% "
                    f"{100 * s['mean_regret']:6.2f}% {s['collapses']:7d} {s['median_search_ms'] or float('nan'):7.0f}",
                    flush=True,
                )
    write_figures(args.json, {"queries": str(path), "n_queries": len(queries), "results": rows}, args.models)
    print(f"{time.perf_counter() - start:.0f} s in all")


if __name__ == "__main__":
    main()

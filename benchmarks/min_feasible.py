"""predict_design's feasibility threshold, `min_feasible`, on validation queries (never the test
queries the figures use): how often a choice collapses, and what a higher threshold costs.

    python -m surrogate.evaluate +experiment=tpu95a evaluate.split=val                 # 24 queries
    python -m surrogate.evaluate +experiment=tpu95a evaluate.split=val evaluate.n_queries=48 \\
        evaluate.seed=7 paths.reports=reports/tpu95a_val/seed7                        # 48 more
    python -m surrogate.evaluate +experiment=tpu95a evaluate.split=val evaluate.n_queries=72 \\
        evaluate.seed=11 paths.reports=reports/tpu95a_val/seed11                      # 72 more
    python benchmarks/min_feasible.py [--queries FILE ...] [--models DIR ...] [--levels 0.9 0.95]

A choice sits where the search presses it, against P(feasible) = min_feasible: a calibrated model
sees up to 1 - min_feasible of the choices whose optimum lies at the feasibility edge collapse, and
24 queries are too few to read a rate of a few in a hundred off. So the queries of several draws
are pooled (a query in two draws counts once). For every model and threshold, each choice is
simulated by the FE; prints the median, 95th percentile and mean regret (a collapse counts 1), the
collapses and the queries refused, and writes them, with each query's regret, to a JSON.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from _cases import write_figures
from _regrets import choice_regrets, require_models

DRAWS = [
    "reports/tpu95a/selection_val.json",
    "reports/tpu95a_val/seed7/selection_val.json",
    "reports/tpu95a_val/seed11/selection_val.json",
]


def pooled(paths: list[Path]) -> list[dict]:
    """The queries of every draw (`surrogate.evaluate`'s JSON), each (object, force) once, in order."""
    seen, queries = set(), []
    for path in paths:
        for q in json.loads(path.read_text())["queries"]:
            key = tuple(round(float(q["query"][k]), 9) for k in ("a1", "a2", "e2", "F"))
            if key not in seen:
                seen.add(key)
                queries.append(q)
    return queries


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", nargs="+", default=DRAWS, help="evaluate's selection_val.json of each draw")
    parser.add_argument("--models", nargs="+", default=["models/tpu95a", "models/tpu95a_active"])
    parser.add_argument("--levels", type=float, nargs="+", default=[0.9, 0.93, 0.95, 0.97], help="min_feasible")
    parser.add_argument("--json", default="reports/benchmarks/min_feasible.json")
    args = parser.parse_args()
    paths = [Path(p) for p in args.queries]
    missing = [str(p) for p in paths if not p.exists()]
    if missing:
        raise SystemExit(f"--queries: {', '.join(missing)} missing: the draws are made as this script's docstring says")
    bad = [v for v in args.levels if not 0 <= v < 1]
    if bad:
        raise SystemExit(f"--levels {bad}: min_feasible must lie in [0, 1)")
    require_models(args.models)
    queries = pooled(paths)
    print(f"{len(queries)} queries from {len(paths)} draws")
    head = ("level", "median", "p95", "mean", "collapse", "refused")
    print(f"{'model':24s} " + " ".join(f"{h:>8s}" for h in head))
    rows, start = [], time.perf_counter()
    for model in args.models:
        for level in args.levels:
            s = {"model": model, "min_feasible": level} | choice_regrets(
                model, queries, per_query=True, min_feasible=level
            )
            rows.append(s)
            print(
                f"{model:24s} {level:8.3g} {100 * s['median_regret']:7.2f}% {100 * s['p95_regret']:7.2f}% "
                f"{100 * s['mean_regret']:7.2f}% {s['collapses']:8d} {s['no_answer']:8d}",
                flush=True,
            )
    figures = {"queries": [str(p) for p in paths], "n_queries": len(queries), "results": rows}
    write_figures(args.json, figures, args.models)
    print(f"{time.perf_counter() - start:.0f} s in all")


if __name__ == "__main__":
    main()

"""docs/results.md's sections on choosing a design: regret against the FE, its spread over training
seeds, the search's settings, its latency, and the trade-offs (fronts, constraints, force bands)."""

from __future__ import annotations

import numpy as np

from ._tables import FIT_METRICS, ms, pct, table

__all__ = [
    "EVALUATE",
    "SELECTORS",
    "latency",
    "min_feasible",
    "pareto",
    "recipe_regret",
    "search_settings",
    "selection",
    "selection_seeds",
]

EVALUATE = "python -m surrogate.evaluate +experiment=tpu95a"
SELECTORS = {
    "surrogate": "`predict_design` (the surrogate alone)",
    "surrogate_verified": "`predict_design(verify=True)` (the FE checks its top 5)",
    "lookup": "the paper's lookup (Eq. 4 + Algorithm 1)",
    "knn": "kNN",
}


def _collapses(queries: list[dict], selector: str) -> int:
    return sum(q["selectors"][selector]["status"] != "ok" for q in queries if selector in q["selectors"])


def selection(data: dict) -> str:
    s, queries = data["summary"], data["queries"]
    rows = []
    for key, name in SELECTORS.items():
        if key not in s:
            continue
        r = s[key]
        time = r.get("median_latency_ms"), r.get("median_time_s")
        when = ms(time[0]) if time[0] is not None else (f"{time[1]:.2f} s" if time[1] is not None else "")
        row = [pct(r["median_regret"]), pct(r["p95_regret"]), pct(r["mean_regret"]), _collapses(queries, key), when]
        rows.append([name] + row)
    rows.append(["FE brute force (the truth)", "0", "0", "0", "0", f"{s['fe']['median_brute_force_s']:.0f} s"])
    return "\n".join(
        [
            f"{s['n_queries']} held-out objects and forces, each selector's choice simulated by the FE, regret = 1 - "
            "its w_G / the FE optimum's on a 41 x 41 (a, h) grid (1 for a choice that over-shoots), "
            "`reports/tpu95a/selection.json`:",
            "",
            table(["selector", "median regret", "95th pct", "mean", "collapses", "time per query"], rows),
            "",
            f"Mean regret of the lookup over the surrogate's: {s['lookup_over_surrogate_mean_regret']:.0f}x "
            f"({s['lookup_over_surrogate_verified_mean_regret']:.0f}x with `verify=True`).",
        ]
    )


def _seed_rows(fits: list[dict], splits: list[str], label: str = "") -> list[list[str]]:
    """A table's rows for fits over seeds: each seed's test metrics and regrets, then (for more than
    one) the median of each figure over the seeds, the collapses' total."""

    def cells(r: dict) -> list[str]:
        regrets = [f"{pct(r[k]['median_regret'])} / {pct(r[k]['p95_regret'])}, {r[k]['collapses']}" for k in splits]
        return [fmt(r[k]) for k, (_, fmt) in FIT_METRICS.items()] + regrets

    rows = [[f"{label}seed {r['seed']}", *cells(r)] for r in fits]
    if len(fits) > 1:
        middle = {k: float(np.median([r[k] for r in fits])) for k in FIT_METRICS}
        for k in splits:
            middle[k] = {m: float(np.median([r[k][m] for r in fits])) for m in ("median_regret", "p95_regret")}
            middle[k]["collapses"] = f"{sum(r[k]['collapses'] for r in fits)} in all"
        rows.append([f"{label}median over the seeds", *cells(middle)])
    return rows


def _seed_header(queries: dict, splits: list[str], first: str = "fit") -> list[str]:
    names = {"test": "test queries", "val": "validation queries"}
    header = [first, *(label for label, _ in FIT_METRICS.values())]
    return header + [f"{names[k]} ({queries[k]}): regret median / 95th pct, collapses" for k in splits]


def selection_seeds(d: dict) -> str:
    splits = [k for k in ("test", "val") if k in d["queries"]]
    return "\n".join(
        [
            f"The `{d['experiment']}` surrogate trained as `make train` trains it but for `train.seed` (the initial "
            "weights, the batches' order, the calibration's folds; the data and its split the same), its test "
            "metrics and its choices on the held-out queries of the section above and on the validation "
            "queries, each simulated by the FE. A change of the model read off one fit's regret is to be "
            "read against this spread:",
            "",
            table(_seed_header(d["queries"], splits), _seed_rows(d["rows"], splits)),
        ]
    )


def recipe_regret(d: dict) -> str:
    splits = [k for k in ("test", "val") if k in d["queries"]]
    base = f"`{d['base'].split()[0]}`"
    rows, lines = [], []
    for level, diff in d["difference"].items():
        for name, label in (("head", "this code"), ("base", base)):
            seeds = d["codes"][name][level]
            p = d["pooled"][name][level]
            middle = _seed_rows(seeds, splits)[-1][1:]  # the median over the seeds (one seed: its own row)
            pooled = f"{pct(p['median_regret'])} / {pct(p['p95_regret'])} / {pct(p['mean_regret'])}, {p['collapses']}"
            rows.append([label, level, *middle, pooled])
        spread = ", ".join(
            f"{what} {100 * diff[k]['value']:+.2f} pt (90% interval {100 * diff[k]['interval_90'][0]:+.2f} to "
            f"{100 * diff[k]['interval_90'][1]:+.2f})"
            for k, what in (("median", "median"), ("p95", "95th percentile"))
        )
        lines.append(f"- at min_feasible {level}, this code's pooled regret less the base's: {spread}")
    choices = d["pooled"]["head"][next(iter(d["difference"]))]["choices"]
    header = _seed_header(d["queries"], splits, "code")
    header = [
        header[0],
        "min_feasible",
        *header[1:],
        f"pooled ({choices} choices): median / 95th pct / mean, collapses",
    ]
    return "\n".join(
        [
            f"This code's `{d['experiment']}` recipe against the base commit {base}: each trained on the same "
            "dataset for each seed on this machine and scored by its own code at the same thresholds, on the same "
            "held-out queries, each choice simulated by the FE; the fits' figures are medians over the seeds, "
            "the pooled ones over every seed's choices on both splits:",
            "",
            table(header, rows),
            "",
            *lines,
            "",
            "The intervals resample the queries (each drawn query keeps both codes' seeds).",
        ]
    )


def latency(d: dict) -> str:
    def cell(key: str) -> str:
        r = d[key]
        return f"{r['median_ms']:.1f} ms ({r['min_ms']:.1f}-{r['max_ms']:.1f})"

    rows = [
        ["one torch thread (the default)", cell("idle/one_thread"), cell("busy/one_thread")],
        [
            f"torch's own {d['torch_threads']} threads",
            cell("idle/torch_default_threads"),
            cell("busy/torch_default_threads"),
        ],
    ]
    return "\n".join(
        [
            f"`predict_design` with `{d['model']}`, {d['queries']} queries on {d['machine_cores']} cores, idle and "
            "with one process spinning on each core; median (min-max):",
            "",
            table(["threads", "idle", "cores busy"], rows),
            "",
            f"Against FE brute force on the same grid ({d['fe_brute_force_s']:.1f} s): {d['speedup']:.0f}x.",
        ]
    )


def search_settings(d: dict) -> str:
    rows = [
        [
            f"`{r['model']}`",
            r["grid"],
            r["refine_steps"],
            pct(r["median_regret"]),
            pct(r["p95_regret"]),
            pct(r["mean_regret"]),
            r["collapses"],
        ]
        for r in d["results"]
    ]
    return "\n".join(
        [
            f"The search's settings on the {d['n_queries']} validation queries (`{d['queries']}`, from "
            f"`{EVALUATE} evaluate.split=val`), not the test queries above; `refine_steps` = 0 is the grid alone:",
            "",
            table(["model", "grid", "refine_steps", "median regret", "95th pct", "mean", "collapses"], rows),
        ]
    )


def min_feasible(d: dict) -> str:
    rows = [
        [
            f"`{r['model']}`",
            f"{r['min_feasible']:g}",
            pct(r["median_regret"]),
            pct(r["p95_regret"]),
            pct(r["mean_regret"]),
            r["collapses"],
            r["no_answer"],
        ]
        for r in d["results"]
    ]
    draws = ", ".join(f"`{q}`" for q in d["queries"])
    return "\n".join(
        [
            f"`predict_design`'s `min_feasible` on {d['n_queries']} validation queries, the draws {draws} of "
            f"`{EVALUATE} evaluate.split=val` pooled, each choice simulated by the FE (a collapse counts as "
            "regret 1 in the mean):",
            "",
            table(["model", "min_feasible", "median regret", "95th pct", "mean", "collapses", "refused"], rows),
        ]
    )


def pareto(d: dict) -> str:
    s = d["summary"]
    rows = [
        [
            "hypervolume of the surrogate's front (re-run by the FE) / the FE grid front's",
            pct(s["median_hv_ratio"]),
            pct(s["min_hv_ratio"]),
        ],
        ["latency of one front (idle, one thread)", ms(s["median_latency_ms"]), ""],
        ["constraints met by the FE of the choice", s["constraints_met"], ""],
    ]
    bands = [q["band"] for q in d.get("queries", [])]
    worst = pct(max(b["shortfall"] for b in bands)) if bands else ""
    rows.append(
        ["force band: the choice's FE worst-case w_G short of the grid's best", pct(s["median_band_shortfall"]), worst]
    )
    lines = [f"{s['n_queries']} of the evaluation's held-out queries:", "", table(["", "median", "worst"], rows)]
    over = [q for q in d.get("queries", []) if any(st != "ok" for st in q["band"]["fe_statuses"])]
    if over:  # a band answer the FE sees over-shoot is a collapse the search did not expect: say so
        names = ", ".join(f"{q['query']['name']} at ({q['band']['a']:g}, {q['band']['h']:g}) mm" for q in over)
        lines += ["", f"Band choices that over-shoot at a force of their band under the FE: {len(over)} ({names})."]
    return "\n".join(lines)

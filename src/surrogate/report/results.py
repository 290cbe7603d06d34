"""docs/results.md: accuracy, regret and speed, drawn from reports/ and the benchmarks' JSON.

Each figure names the command whose output it is; a file not written yet leaves a line saying which
command writes it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ._tables import METRICS, ms, pct, section, table
from .physics import SOURCES

__all__ = ["Sources", "results_page", "COMMANDS", "TRAIN", "EVALUATE"]

TRAIN = "python train.py +experiment=tpu95a"
EVALUATE = "python -m surrogate.evaluate +experiment=tpu95a"
COMMANDS = {
    **{k: SOURCES[k] for k in ("fe", "continuum")},  # the physics page's commands, named once
    "fresh_train": "python benchmarks/fresh_train.py",
    "generate": "python benchmarks/generate.py",
    "profile_fe": "python benchmarks/profile_fe.py",
    "design_selection": "python benchmarks/design_selection.py",
    "search_settings": "python benchmarks/search_settings.py",
    "pareto": "python benchmarks/pareto.py",
    "active_curve": "python benchmarks/active_curve.py",
}
SELECTORS = {
    "surrogate": "`predict_design` (the surrogate alone)",
    "surrogate_verified": "`predict_design(verify=True)` (the FE checks its top 5)",
    "lookup": "the paper's lookup (Eq. 4 + Algorithm 1)",
    "knn": "kNN",
}


@dataclass(frozen=True)
class Sources:
    """Where the figures lie: the benchmarks' JSON, the tpu95a reports and the tpu95a dataset."""

    benchmarks: Path = Path("reports/benchmarks")
    experiment: Path = Path("reports/tpu95a")
    dataset: Path = Path("data/fe/tpu95a")

    def bench(self, key: str) -> Path:
        return self.benchmarks / f"{key}.json"


def _training(m: dict) -> str:
    columns = [("test", "held-out objects"), ("test_designs", "held-out designs"), ("knn", "kNN"), ("gp", "GP")]
    columns = [(p, name) for p, name in columns if f"{p}/flank_rmse_rel" in m]
    rows = [
        [label] + [fmt(m[f"{p}/{key}"]) if f"{p}/{key}" in m else "" for p, _ in columns]
        for key, (label, fmt) in METRICS.items()
    ]
    times = ", ".join(
        f"{k.split('/')[1][:-2].replace('_', ' ')} {v:.0f} s" for k, v in m.items() if k.startswith("time/")
    )
    return "\n".join(
        [
            "The test split (whole cells of the object box that training never saw), the held-out design cells, "
            "and the kNN and GP baselines on the same split (`reports/tpu95a/metrics.json`):",
            "",
            table(["metric"] + [name for _, name in columns], rows),
            "",
            f"The job's own timing: {times}; {m['fit/epochs']} epochs, the best at {m['fit/best_epoch']}, the "
            f"capacity heads' at {m['fit/capacity_epoch']}; capacity spreads scaled by {m['capacity_scale']:.3f} "
            f"(cross-validated; {m['capacity_scale_val']:.3f} on the validation objects alone).",
        ]
    )


def _collapses(queries: list[dict], selector: str) -> int:
    return sum(q["selectors"][selector]["status"] != "ok" for q in queries if selector in q["selectors"])


def _selection(data: dict) -> str:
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


def _latency(d: dict) -> str:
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


def _search_settings(d: dict) -> str:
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


def _pareto(d: dict) -> str:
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


def _generate(d: dict) -> str:
    rows = [
        ["1", f"{d['rows_per_s_1']:.1f}", f"{d['traces_per_s_1']:.1f}", ""],
        [str(d["jobs"]), f"{d['rows_per_s_n']:.1f}", f"{d['traces_per_s_n']:.1f}", pct(d["parallel_efficiency"])],
    ]
    return "\n".join(
        [
            f"The `{d['experiment']}` plan, {d['cases']} cases x {d['forces_per_case']} forces, every trace probed up "
            f"to {d['probe_ceiling_n']:g} N, on a local process pool:",
            "",
            table(["workers", "rows/s", "traces/s", "parallel efficiency"], rows),
            "",
            f"Capacity measured for {pct(d['exact_capacity_share_inside'])} of the cases whose capacity lies under "
            f"the ceiling ({pct(d['exact_capacity_share_all'])} of all); failed rows {pct(d['failed_rows'])}.",
        ]
    )


def _fe(d: dict) -> str:
    rows = [
        [
            name,
            ms(m["median_ms"]),
            f"{m['min_ms']:.1f}-{m['max_ms']:.0f}",
            ms(m["mean_ms"]),
            f"{m['evaluations_median']:.0f}",
            pct(m["failed"]),
        ]
        for name, m in d["models"].items()
    ]
    return "\n".join(
        [
            f"`simulate_grasp`, one force, no probe, {d['n']} Sobol cases over the dataset's box (seed {d['seed']}):",
            "",
            table(["frame", "median", "min-max", "mean", "Newton evaluations", "failed"], rows),
        ]
    )


def _profile(d: dict) -> str:
    rows = [[f"`{r['function']}`", pct(r["share"]), f"{r['us_per_call']:.0f} us", r["calls"]] for r in d["top"][:8]]
    evals = sorted(d["evaluations"])
    return "\n".join(
        [
            f"{d['cases']} cases x {d['forces_per_case']} forces with the probe, under cProfile; Newton evaluations "
            f"a trace: median {evals[len(evals) // 2]}:",
            "",
            table(["function", "share of the time", "per call", "calls"], rows),
        ]
    )


def _fresh_train(d: dict) -> str:
    rows = [[step, f"{s:.0f} s"] for step, s in d["steps_s"].items()]
    return "\n".join(
        [
            f"A clean clone on {d['machine_cores']} cores, `make train` end to end (the environment installed, the "
            f"dataset built, the surrogate trained): {d['total_s'] / 60:.1f} min.",
            "",
            table(["part", "wall time"], rows),
        ]
    )


def _curve_rows(points: list[dict], plan: str) -> list[list[str]]:
    return [
        [
            plan,
            p["n_cases"],
            p["rows"],
            pct(p["median_regret"]),
            pct(p["p95_regret"]),
            p["collapses"],
            p["no_answer"],
            f"{p['capacity_rmse_rel']:.3f}",
            pct(p["flank_rmse_rel"]),
        ]
        for p in points
    ]


def _active_curve(d: dict) -> str:
    header = ["plan", "FE cases", "rows", "median regret", "95th pct", "collapses", "no answer"]
    header += ["capacity RMSE", "flank RMSE"]
    final = [[f"`models/{k}`"] + row[1:] for k, p in d["final"].items() for row in _curve_rows([p], k)]
    return "\n".join(
        [
            f"Regret on the {d['queries']} held-out queries of `surrogate.evaluate` (each model's choice simulated "
            "by the FE) and the models' own test errors, against the FE cases (traces, each with its rows at "
            f"{d['forces_per_case']} forces) their data cost; every curve model trained alike "
            f"(`active.round_train`: {d['recipe']}):",
            "",
            table(header, _curve_rows(d["sobol"], "Sobol") + _curve_rows(d["active"], "active")),
            "",
            "The two final models, each trained as `train` says (calibration cross-validated, the full steps; "
            "their rows per case are their own):",
            "",
            table(header, final),
            "",
            "The curves: `reports/benchmarks/active_curve.png`.",
        ]
    )


def _dataset(m: dict) -> str:
    counts = ", ".join(f"{k} {v}" for k, v in m["counts"].items())
    return f"{m['n_cases']} cases, {m['n_rows']} rows in {m['n_chunks']} chunks; rows by status: {counts}."


SECTIONS: list[tuple[str, Callable[[Sources], tuple[str, Path]], Callable[[dict], str]]] = [
    ("`make train` on a fresh clone", lambda s: (COMMANDS["fresh_train"], s.bench("fresh_train")), _fresh_train),
    ("The surrogate's accuracy", lambda s: (TRAIN, s.experiment / "metrics.json"), _training),
    ("Choosing a design: regret against the FE", lambda s: (EVALUATE, s.experiment / "selection.json"), _selection),
    ("The search's settings", lambda s: (COMMANDS["search_settings"], s.bench("search_settings")), _search_settings),
    ("Design latency", lambda s: (COMMANDS["design_selection"], s.bench("design_selection")), _latency),
    ("Trade-offs: fronts, constraints, bands", lambda s: (COMMANDS["pareto"], s.bench("pareto")), _pareto),
    (
        "Active learning: regret against FE cases",
        lambda s: (COMMANDS["active_curve"], s.bench("active_curve")),
        _active_curve,
    ),
    ("The dataset factory", lambda s: (COMMANDS["generate"], s.bench("generate")), _generate),
    (
        "The tpu95a dataset",
        lambda s: ("python -m surrogate.generate +experiment=tpu95a", s.dataset / "manifest.json"),
        _dataset,
    ),
    ("One FE case", lambda s: (COMMANDS["fe"], s.bench("fe")), _fe),
    ("Where a trace spends its time", lambda s: (COMMANDS["profile_fe"], s.bench("profile_fe")), _profile),
]

INTRO = """# Results

Every figure on this page is drawn from a file that the command named under its heading wrote;
`make docs` (`python -m surrogate.report`) redraws this page, docs/physics.md and the README's
headline table from them. The machine: 2 shared cores, no GPU; timings are medians of one run.
"""


def results_page(src: Sources) -> str:
    """docs/results.md's Markdown from the files `src` points at."""
    parts = [INTRO]
    for title, where, render in SECTIONS:
        command, path = where(src)
        parts.append(section(title, command, path, render))
    return "\n".join(parts)

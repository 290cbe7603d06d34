"""docs/results.md: accuracy, regret and speed, drawn from reports/ and the benchmarks' JSON.

Each figure names the command whose output it is; a file not written yet leaves a line saying which
command writes it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._choosing import EVALUATE
from ._choosing import latency as _latency
from ._choosing import min_feasible as _min_feasible
from ._choosing import pareto as _pareto
from ._choosing import recipe_regret as _recipe_regret
from ._choosing import search_settings as _search_settings
from ._choosing import selection as _selection
from ._choosing import selection_seeds as _selection_seeds
from ._speed import dataset as _dataset
from ._speed import fe as _fe
from ._speed import fresh_train as _fresh_train
from ._speed import generate as _generate
from ._speed import profile as _profile
from ._speed import speedup as _speedup
from ._tables import FIT_METRICS, METRICS, drawn_sections, ms, pct, section, table
from .physics import SOURCES

__all__ = ["Sources", "results_page", "COMMANDS", "TRAIN", "EVALUATE"]

TRAIN = "python train.py +experiment=tpu95a"
COMMANDS = {
    **{k: SOURCES[k] for k in ("fe", "continuum")},  # the physics page's commands, named once
    "fresh_train": "python benchmarks/fresh_train.py --against 2276616",
    "generate": "python benchmarks/generate.py",
    "profile_fe": "python benchmarks/profile_fe.py",
    "design_selection": "python benchmarks/design_selection.py",
    "search_settings": "python benchmarks/search_settings.py",
    "min_feasible": "python benchmarks/min_feasible.py",
    "pareto": "python benchmarks/pareto.py",
    "active_curve": "python benchmarks/active_curve.py",
    "fit_steps": "python benchmarks/fit_steps.py",
    "selection_seeds": "python benchmarks/selection_seeds.py",
    "fit_denormals": "python benchmarks/fit_denormals.py",
    "speedup": "python benchmarks/speedup.py",
    "recipe_regret": "python benchmarks/recipe_regret.py",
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
            f"The job's own timing: {times}; {m['fit/epochs']} epochs, the best at {m['fit/best_epoch']} (the "
            "capacity heads trained apart after it, for train.capacity_steps); capacity spreads scaled by "
            f"{m['capacity_scale']:.3f} "
            f"(cross-validated; {m['capacity_scale_val']:.3f} on the validation objects alone).",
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


def _fit_steps(d: dict) -> str:
    by_steps: dict[int, list[dict]] = {}
    for r in d["rows"]:
        by_steps.setdefault(r["steps"], []).append(r)
    seeds = max(len(runs) for runs in by_steps.values())

    def spread(values: list[float], fmt: Callable[[float], str]) -> str:
        # the median over the seeds, and their range
        ordered = sorted(values)
        middle = fmt(float(np.median(ordered)))
        return middle if len(ordered) == 1 else f"{middle} [{fmt(ordered[0])}, {fmt(ordered[-1])}]"

    rows = [
        [
            steps,
            spread([r["epochs"] for r in runs], lambda v: f"{v:g}"),
            spread([r["fit_s"] for r in runs], lambda v: f"{v:.0f} s"),
        ]
        + [spread([r[k] for r in runs], fmt) for k, (_, fmt) in FIT_METRICS.items()]
        for steps, runs in by_steps.items()
    ]
    header = ["steps", "epochs", "fit"] + [label for label, _ in FIT_METRICS.values()]
    over = (
        f" once for each of {seeds} seeds (`train.seed`: the initial weights and the batches' order); each "
        "cell is the median over the seeds, the lowest and highest in brackets"
        if seeds > 1
        else ""
    )
    return (
        f"The `{d['experiment']}` surrogate trained for each number of optimiser steps (`train.steps`){over}, "
        "scored on the test split (unseen object cells and held-out designs):\n\n" + table(header, rows)
    )


def _fit_denormals(d: dict) -> str:
    step, fold = d["fit_step_ms"], d["fold_s"]
    rows = [
        ["fit step, from the trained weights (median of runs)", ms(step["kept"]), ms(step["flushed"])],
        [
            f"one calibration fold, {d['fold_epochs']} epochs, one thread",
            f"{fold['kept']:.1f} s",
            f"{fold['flushed']:.1f} s",
        ],
    ]
    return "\n".join(
        [
            f"Training on the `{d['experiment']}` data with float denormals kept, and flushed to zero as the "
            "job trains (`surrogate.fit_numerics.denormals_flushed`), each in a fresh process:",
            "",
            table(["", "denormals kept", "flushed"], rows),
        ]
    )


SECTIONS: list[tuple[str, Callable[[Sources], tuple[str, Path]], Callable[[dict], str]]] = [
    ("`make train` on a fresh clone", lambda s: (COMMANDS["fresh_train"], s.bench("fresh_train")), _fresh_train),
    ("The surrogate's accuracy", lambda s: (TRAIN, s.experiment / "metrics.json"), _training),
    ("What the fit's length buys", lambda s: (COMMANDS["fit_steps"], s.bench("fit_steps")), _fit_steps),
    (
        "Training with denormals flushed",
        lambda s: (COMMANDS["fit_denormals"], s.bench("fit_denormals")),
        _fit_denormals,
    ),
    ("Choosing a design: regret against the FE", lambda s: (EVALUATE, s.experiment / "selection.json"), _selection),
    (
        "Regret over training seeds",
        lambda s: (COMMANDS["selection_seeds"], s.bench("selection_seeds")),
        _selection_seeds,
    ),
    (
        "Regret of this recipe against an earlier one",
        lambda s: (COMMANDS["recipe_regret"], s.bench("recipe_regret")),
        _recipe_regret,
    ),
    ("The search's settings", lambda s: (COMMANDS["search_settings"], s.bench("search_settings")), _search_settings),
    ("The feasibility threshold", lambda s: (COMMANDS["min_feasible"], s.bench("min_feasible")), _min_feasible),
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
    (
        "Against the factory before one press for every force",
        lambda s: (COMMANDS["speedup"], s.bench("speedup")),
        _speedup,
    ),
    ("Where a trace spends its time", lambda s: (COMMANDS["profile_fe"], s.bench("profile_fe")), _profile),
]

INTRO = """# Results

Every figure on this page is drawn from a file that the command named under its heading wrote;
`make docs` (`python -m surrogate.report`) redraws this page, docs/physics.md and the README's
headline table from them. A section measured on an earlier FE revision than the code's, or drawn
from a model that has been trained again since, is marked stale. The machine: 2 shared cores, no
GPU; timings are medians of one run.
"""


def results_page(src: Sources, earlier: str = "") -> str:
    """docs/results.md's Markdown from the files `src` points at; a section whose file is missing
    is kept from `earlier`, the page as last drawn (see `section`)."""
    parts, drawn = [INTRO], drawn_sections(earlier)
    for title, where, render in SECTIONS:
        command, path = where(src)
        parts.append(section(title, command, path, render, drawn))
    return "\n".join(parts)

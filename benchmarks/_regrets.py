"""The regret of a model's choices on held-out queries with their FE optima (as `surrogate.evaluate`
writes them), each choice simulated by the FE: what active_curve.py and search_settings.py score."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from surrogate import FinRayDesign, Superquadric, simulate_grasp
from surrogate.evaluate import regret
from surrogate.model_files import load_model
from surrogate.queries import physics
from surrogate.select import NoFeasibleDesign, predict_design


def require_models(models: list[str]) -> None:
    """End the benchmark, before any work, when a model folder has no model file: one missing
    half-way would lose the others' figures."""
    missing = [m for m in models if not (Path(m) / "surrogate.pt").exists()]
    if missing:
        raise SystemExit(
            f"--models: no model file in {', '.join(missing)} (models/tpu95a: make train; models/tpu95a_active: "
            "python -m surrogate.active +experiment=tpu95a_active); name the models there are with --models"
        )


def regret_summary(regrets, statuses: list[str]) -> dict:
    """Median, 95th-percentile and mean regret over choices (regrets of any shape, one FE status
    each: "refused" where there was no choice), the choices that collapse and those refused."""
    regrets = np.ravel(regrets)
    return {
        "median_regret": float(np.median(regrets)),
        "p95_regret": float(np.percentile(regrets, 95)),
        "mean_regret": float(np.mean(regrets)),
        "collapses": sum(s not in ("ok", "refused") for s in statuses),
        "no_answer": statuses.count("refused"),
    }


def choice_regrets(model: str | Path, queries: list[dict], *, per_query: bool = False, **search) -> dict:
    """Median, 95th-percentile and mean regret of predict_design(**search) on `model` over the
    queries (a query it refuses counts as regret 1), the choices that collapse, those refused, and
    the median search time, ms (None when it refused them all); with `per_query`, also each query's
    regret and FE status ("refused" where there was no choice), in order."""
    _, meta = load_model(model)
    material, geometry, grasp = physics(meta)
    regrets, statuses, times = [], [], []
    for q in queries:
        obj, F = Superquadric(q["query"]["a1"], q["query"]["a2"], q["query"]["e2"]), q["query"]["F"]
        optimum = q["fe_optimum"]["quality"]
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # out-of-range notes: the queries are fixed
                c = predict_design(obj, F, model=str(model), **search)
        except NoFeasibleDesign:
            regrets.append(regret(optimum, 0.0))
            statuses.append("refused")
            continue
        times.append(c.latency_s)
        r = simulate_grasp(FinRayDesign(c.a, c.h), obj, F, material=material, geometry=geometry, **grasp)
        regrets.append(regret(optimum, r.quality))
        statuses.append(r.status)
    figures = regret_summary(regrets, statuses)
    figures["median_search_ms"] = 1e3 * float(np.median(times)) if times else None
    if per_query:
        figures |= {"regrets": [float(r) for r in regrets], "statuses": statuses}
    return figures

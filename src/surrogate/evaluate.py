"""How close each selector comes to the FE optimum: regret, latency and speed-up, with plots.

    python -m surrogate.evaluate +experiment=tpu95a

For held-out (object, force) queries, FE brute force on a fine (a, h) grid gives the optimum; each
selector's choice is simulated too, and its regret is (q_FE(optimum) - q_FE(choice)) / q_FE(optimum).
Selectors: `surrogate` (predict_design alone), `surrogate_verified` (predict_design with
verify=True: the FE checks its top k, or when none holds those of the search with a print-
tolerance margin, and the best is taken), `lookup` (the paper's Eq. 4
and Algorithm 1 over a stored grid) and `knn`.
Writes reports/NAME/selection.json and selection_maps.png (selection_val.* for evaluate.split=val,
queries from the validation objects, to tune settings on), and logs them to MLflow.
"""

from __future__ import annotations

import json
import logging
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ._evaluate_plot import _pct as _pct
from ._evaluate_plot import _plot_maps
from ._evaluate_truth import _brute_force, _lookup_store
from .baselines import select_knn, select_lookup
from .data import load_dataset
from .geometry import FingerGeometry, FinRayDesign
from .jobs import hydra_entry, path_of
from .materials import Material
from .objects import Superquadric
from .queries import physics
from .select import NoFeasibleDesign, load_selector_model, predict_design
from .simulate import FE_REVISION, simulate_grasp
from .tracking import experiment_id
from .training import split, unseen_object_rows

log = logging.getLogger(__name__)

__all__ = ["evaluate", "regret"]


def regret(optimum: float, chosen: float) -> float:
    """Relative regret of a choice against the FE optimum (0 = as good; 1 = worthless)."""
    return float((optimum - chosen) / optimum) if optimum > 0 else 0.0


def _queries(cfg: dict, df: pd.DataFrame, parts: dict[str, np.ndarray]) -> list[dict]:
    """Held-out (object, force) queries from rows whose object cells training never saw: the test
    split's (the figures), or the validation split's (`evaluate.split=val`: to tune settings on)."""
    rows = df.iloc[unseen_object_rows(parts) if _split(cfg) == "test" else parts["val"]]
    rng = np.random.default_rng(cfg["evaluate"]["seed"])
    picks = rng.choice(len(rows), size=min(cfg["evaluate"]["n_queries"], len(rows)), replace=False)
    return [
        {"a1": float(r.a1), "a2": float(r.a2), "e2": float(r.e2), "F": float(r.F), "name": f"held-out {i}"}
        for i, (_, r) in enumerate(rows.iloc[picks].iterrows())
    ]


def _split(cfg: dict) -> str:
    """`evaluate.split`: test (the figures) or val (queries to tune settings on)."""
    split_name = cfg["evaluate"].get("split", "test")
    if split_name not in ("test", "val"):
        raise ValueError(f"evaluate.split = {split_name!r}: must be test or val")
    return split_name


def _suffix(cfg: dict, sep: str) -> str:
    """What names this split's outputs apart from the test split's: '' for test, else sep + split."""
    return "" if _split(cfg) == "test" else f"{sep}{_split(cfg)}"


@dataclass(frozen=True)
class _Setup:
    """What every query of a run shares: the settings, the model and its physics, the baselines' data."""

    ev: dict  # the evaluate config group
    optimum: Path  # the folder of the cached FE brute-force maps (paths.optimum)
    model_dir: str
    meta: dict  # the model's metadata (input ranges, physics)
    material: Material
    geometry: FingerGeometry
    grasp: dict  # simulate_grasp's grasp options
    store: pd.DataFrame  # the lookup baseline's stored grid
    train_rows: pd.DataFrame  # the kNN baseline's training rows


def evaluate(cfg: dict) -> dict:
    """Run the comparison; returns the summary written to reports/NAME/selection.json."""
    model_dir = str(path_of(cfg, "models"))
    net, meta = load_selector_model(model_dir)  # refuses a model of another FE's data
    material, geometry, grasp = physics(meta)
    df = load_dataset(path_of(cfg, "dataset"))
    parts = split(df, cfg["data"], {"object": cfg["generate"]["object"], "design": cfg["generate"]["design"]})
    train_rows = df.iloc[parts["train"]]
    store = _lookup_store(cfg)
    setup = _Setup(
        cfg["evaluate"], path_of(cfg, "optimum"), model_dir, meta, material, geometry, grasp, store, train_rows
    )
    results = [_run_query(q, setup) for q in _queries(cfg, df, parts)]
    summary = _summarise(results)
    _write_report(cfg, results, net, summary, {model_dir: meta.get("mlflow_run_id")})
    log.info("summary: %s", summary)
    return summary


def _run_query(q: dict, setup: _Setup) -> dict:
    """One query's FE optimum, each selector's choice simulated and scored, and the maps to draw."""
    obj = Superquadric(q["a1"], q["a2"], q["e2"])
    F = q["F"]
    truth = _brute_force(obj, F, setup.meta, setup.ev, setup.optimum)
    picks, latency, verified_time = _picks(obj, F, setup)
    entry = {
        "query": q,
        "fe_optimum": {"a": truth["a"], "h": truth["h"], "quality": truth["fe_quality"]},
        "fe_grid_time_s": truth["wall_time"],
        "surrogate_latency_s": latency,
        "surrogate_verified_time_s": verified_time,
        "selectors": {name: _score(pick, obj, F, truth, setup) for name, pick in picks.items()},
    }
    entry["maps"] = {"fe": truth["map"], "a_values": truth["a_values"], "h_values": truth["h_values"]}
    log.info(
        "%s F=%.2f: optimum %.4f; %s",
        q["name"],
        F,
        truth["fe_quality"],
        {k: round(v["regret"], 4) for k, v in entry["selectors"].items()},
    )
    return entry


def _picks(obj: Superquadric, F: float, setup: _Setup) -> tuple[dict, float, float]:
    """Each selector's (a, h) mm (None: no design holds), and the surrogate's and verified one's times, s."""
    ev = setup.ev
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        t0 = time.perf_counter()
        settings = {"risk": ev["risk"], "min_feasible": ev["min_feasible"], "tolerance": tuple(ev["tolerance"])}
        choice = _answer(obj, F, setup.model_dir, settings)
        latency = time.perf_counter() - t0
        t0 = time.perf_counter()
        checked = _answer(obj, F, setup.model_dir, settings | {"verify": True, "top_k": ev["verify_top_k"]})
        verified_time = time.perf_counter() - t0
    picks = {
        "surrogate": choice,
        "surrogate_verified": checked,
        "lookup": (lambda r: (r["a"], r["h"]))(
            select_lookup(obj, F, setup.store, **{k: ev["lookup"][k] for k in ("alpha", "beta", "sigma")})
        ),
        "knn": (lambda r: (r["a"], r["h"]))(
            select_knn(obj, F, setup.train_rows, k=ev["knn_k"], design_space=setup.meta["input_ranges"]["design"])
        ),
    }
    return picks, latency, verified_time


def _score(pick: tuple[float, float] | None, obj: Superquadric, F: float, truth: dict, setup: _Setup) -> dict:
    """A selector's choice simulated with the FE, and its regret against the FE optimum `truth`."""
    if pick is None:  # the selector said no design holds: worth nothing where one does
        no_regret = regret(truth["fe_quality"], 0.0)
        return {"a": None, "h": None, "fe_quality": 0.0, "status": "no design", "regret": no_regret}
    a, h = pick
    r = simulate_grasp(FinRayDesign(a, h), obj, F, material=setup.material, geometry=setup.geometry, **setup.grasp)
    return {
        "a": a,
        "h": h,
        "fe_quality": r.quality,
        "status": r.status,
        "regret": regret(truth["fe_quality"], r.quality),
    }


def _write_report(cfg: dict, results: list[dict], net, summary: dict, models: dict[str, str | None]) -> None:
    """selection[_val].json and its maps picture into the report folder, both logged to MLflow;
    `models`: the model folder and the MLflow run that trained it (the pages mark the figures once
    it is trained again)."""
    report = path_of(cfg, "reports")
    report.mkdir(parents=True, exist_ok=True)
    public = [{k: v for k, v in e.items() if k != "maps"} for e in results]
    name = "selection" + _suffix(cfg, "_")
    figures = {"summary": summary, "queries": public, "model_runs": models, "fe_revision": FE_REVISION}
    (report / f"{name}.json").write_text(json.dumps(figures, indent=2))
    plot = _plot_maps(results, net, report / f"{name}_maps.png", _split(cfg), summary)
    _log_mlflow(cfg, summary, [report / f"{name}.json", plot])


def _answer(obj: Superquadric, F: float, model_dir: str, settings: dict) -> tuple[float, float] | None:
    """predict_design's (a, h) mm, or None where it says that no design holds."""
    try:
        c = predict_design(obj, F, model=model_dir, **settings)
    except NoFeasibleDesign as err:
        log.warning("%s", err)
        return None
    return c.a, c.h


def _summarise(results: list[dict]) -> dict:
    out: dict = {}
    for name in results[0]["selectors"]:
        r = np.array([e["selectors"][name]["regret"] for e in results])
        out[name] = {
            "median_regret": float(np.median(r)),
            "p95_regret": float(np.percentile(r, 95)),
            "mean_regret": float(np.mean(r)),
        }
    lat = np.array([e["surrogate_latency_s"] for e in results])
    fe = np.array([e["fe_grid_time_s"] for e in results])
    out["surrogate"]["median_latency_ms"] = float(np.median(lat) * 1e3)
    out["surrogate_verified"]["median_time_s"] = float(np.median([e["surrogate_verified_time_s"] for e in results]))
    out["fe"] = {"median_brute_force_s": float(np.median(fe))}
    out["speedup_vs_fe"] = float(np.median(fe) / np.median(lat))
    lk = out["lookup"]["mean_regret"]
    for name in ("surrogate", "surrogate_verified"):
        sg = out[name]["mean_regret"]
        out[f"lookup_over_{name}_mean_regret"] = float(lk / sg) if sg > 0 else float("inf")
    out["n_queries"] = len(results)
    return out


def _log_mlflow(cfg: dict, summary: dict, files: list[Path]) -> None:
    """The summary's figures and the report's files as a run of their own ("role" evaluate), through
    a client: the process's MLflow settings (tracking URI, active experiment) stay as they were."""
    from mlflow import MlflowClient

    uri = cfg["mlflow"]["tracking_uri"]
    client = MlflowClient(uri)
    experiment = experiment_id(client, uri, cfg["mlflow"]["experiment"])
    tags = {"role": "evaluate", "model": str(path_of(cfg, "models"))}
    run = client.create_run(experiment, run_name=f"evaluate-{cfg['name']}" + _suffix(cfg, "-"), tags=tags)
    run_id = run.info.run_id
    try:
        for sel, vals in summary.items():
            if isinstance(vals, dict):
                for k, v in vals.items():
                    client.log_metric(run_id, f"select/{sel}/{k}", float(v))
        client.log_metric(run_id, "select/speedup_vs_fe", summary["speedup_vs_fe"])
        for f in files:
            client.log_artifact(run_id, str(f))
    except BaseException:
        client.set_terminated(run_id, status="FAILED")
        raise
    client.set_terminated(run_id, status="FINISHED")


def main() -> None:
    """Hydra entry point: `python -m surrogate.evaluate +experiment=NAME [overrides]`."""
    hydra_entry(evaluate, "surrogate.evaluate")


if __name__ == "__main__":
    main()

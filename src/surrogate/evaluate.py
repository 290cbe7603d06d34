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
from pathlib import Path

import numpy as np
import pandas as pd

from ._files import atomic_path
from .baselines import select_fe, select_knn, select_lookup
from .data import load_dataset
from .generate import generate, hydra_entry
from .geometry import FinRayDesign
from .objects import Superquadric, load_library
from .queries import physics
from .select import NoFeasibleDesign, load_selector_model, predict_design
from .simulate import simulate_grasp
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


def _lookup_store(cfg: dict) -> pd.DataFrame:
    """The paper's stored regular grid over the library objects inside the training ranges."""
    box = cfg["generate"]["object"]
    objects = [
        {"name": n, "a1": o.a1, "a2": o.a2, "e2": o.e2}
        for n, o in load_library().items()
        if box["a1"][0] <= o.a1 <= box["a1"][1]
        and box["a2"][0] <= o.a2 <= box["a2"][1]
        and box["e2"][0] <= o.e2 <= box["e2"][1]
    ]
    store_cfg = dict(cfg)
    store_cfg["generate"] = dict(cfg["generate"]) | {
        "plan": "grid",
        "objects": objects,
        "out": cfg["evaluate"]["lookup"]["out"],
    }
    generate(store_cfg)
    return load_dataset(cfg["evaluate"]["lookup"]["out"])


def _brute_force(obj: Superquadric, F: float, meta: dict, ev: dict) -> dict:
    """select_fe on the fine grid, cached on disk: the FE optimum of a query never changes."""
    import hashlib

    key = json.dumps(
        {
            "obj": [obj.a1, obj.a2, obj.e2],
            "F": F,
            "grid": ev["fe_grid"],
            "material": meta["material"],
            "geometry": meta["geometry"],
            "grasp": meta.get("grasp", {}),
        },
        sort_keys=True,
    )
    folder = Path(ev["cache"])
    file = folder / f"{hashlib.sha256(key.encode()).hexdigest()[:16]}.npz"
    if file.exists():
        z = np.load(file)
        return {
            "a": float(z["a"]),
            "h": float(z["h"]),
            "fe_quality": float(z["q"]),
            "map": z["map"],
            "a_values": z["a_values"],
            "h_values": z["h_values"],
            "wall_time": float(z["wall_time"]),
        }
    truth = select_fe(obj, F, meta=meta, grid=ev["fe_grid"], n_jobs=ev["n_jobs"])
    folder.mkdir(parents=True, exist_ok=True)
    with atomic_path(file) as tmp:
        np.savez(
            tmp,
            a=truth["a"],
            h=truth["h"],
            q=truth["fe_quality"],
            map=truth["map"],
            a_values=truth["a_values"],
            h_values=truth["h_values"],
            wall_time=truth["wall_time"],
        )
    return truth


def evaluate(cfg: dict) -> dict:
    """Run the comparison; returns the summary written to reports/NAME/selection.json."""
    ev = cfg["evaluate"]
    model_dir = cfg["train"]["model_dir"]
    net, meta = load_selector_model(model_dir)
    material, geometry, grasp = physics(meta)
    df = load_dataset(cfg["generate"]["out"])
    parts = split(df, cfg["data"], {"object": cfg["generate"]["object"], "design": cfg["generate"]["design"]})
    train_rows = df.iloc[parts["train"]]
    store = _lookup_store(cfg)
    queries = _queries(cfg, df, parts)
    results = []
    for q in queries:
        obj = Superquadric(q["a1"], q["a2"], q["e2"])
        F = q["F"]
        truth = _brute_force(obj, F, meta, ev)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            t0 = time.perf_counter()
            settings = {"risk": ev["risk"], "min_feasible": ev["min_feasible"], "tolerance": tuple(ev["tolerance"])}
            choice = _answer(obj, F, model_dir, settings)
            latency = time.perf_counter() - t0
            t0 = time.perf_counter()
            checked = _answer(obj, F, model_dir, settings | {"verify": True, "top_k": ev["verify_top_k"]})
            verified_time = time.perf_counter() - t0
        picks = {
            "surrogate": choice,
            "surrogate_verified": checked,
            "lookup": (lambda r: (r["a"], r["h"]))(
                select_lookup(obj, F, store, **{k: ev["lookup"][k] for k in ("alpha", "beta", "sigma")})
            ),
            "knn": (lambda r: (r["a"], r["h"]))(
                select_knn(obj, F, train_rows, k=ev["knn_k"], design_space=meta["input_ranges"]["design"])
            ),
        }
        entry = {
            "query": q,
            "fe_optimum": {"a": truth["a"], "h": truth["h"], "quality": truth["fe_quality"]},
            "fe_grid_time_s": truth["wall_time"],
            "surrogate_latency_s": latency,
            "surrogate_verified_time_s": verified_time,
            "selectors": {},
        }
        for name, pick in picks.items():
            if pick is None:  # the selector said no design holds: worth nothing where one does
                no_regret = regret(truth["fe_quality"], 0.0)
                entry["selectors"][name] = {
                    "a": None,
                    "h": None,
                    "fe_quality": 0.0,
                    "status": "no design",
                    "regret": no_regret,
                }
                continue
            a, h = pick
            r = simulate_grasp(FinRayDesign(a, h), obj, F, material=material, geometry=geometry, **grasp)
            entry["selectors"][name] = {
                "a": a,
                "h": h,
                "fe_quality": r.quality,
                "status": r.status,
                "regret": regret(truth["fe_quality"], r.quality),
            }
        entry["maps"] = {"fe": truth["map"], "a_values": truth["a_values"], "h_values": truth["h_values"]}
        results.append(entry)
        log.info(
            "%s F=%.2f: optimum %.4f; %s",
            q["name"],
            F,
            truth["fe_quality"],
            {k: round(v["regret"], 4) for k, v in entry["selectors"].items()},
        )
    summary = _summarise(results)
    report = Path(cfg["train"]["report_dir"])
    report.mkdir(parents=True, exist_ok=True)
    public = [{k: v for k, v in e.items() if k != "maps"} for e in results]
    name = "selection" + _suffix(cfg, "_")
    (report / f"{name}.json").write_text(json.dumps({"summary": summary, "queries": public}, indent=2))
    plot = _plot_maps(results, net, report / f"{name}_maps.png", _split(cfg), summary)
    _log_mlflow(cfg, summary, [report / f"{name}.json", plot])
    log.info("summary: %s", summary)
    return summary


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


def _plot_maps(results: list[dict], net, path: Path, split: str, summary: dict) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import torch

    n = len(results)
    fig, axes = plt.subplots(n, 2, figsize=(9, 3.2 * n), squeeze=False)
    markers = {
        "surrogate": ("*", "tab:red"),
        "surrogate_verified": ("P", "tab:orange"),
        "lookup": ("s", "tab:green"),
        "knn": ("^", "tab:purple"),
    }
    for row, e in zip(axes, results):
        av, hv = e["maps"]["a_values"], e["maps"]["h_values"]
        A, H = np.meshgrid(av, hv, indexing="ij")
        q = e["query"]
        x = torch.tensor(
            np.column_stack(
                [
                    A.ravel(),
                    H.ravel(),
                    np.full(A.size, q["F"]),
                    np.full(A.size, q["a1"]),
                    np.full(A.size, q["a2"]),
                    np.full(A.size, q["e2"]),
                ]
            ),
            dtype=torch.float32,
        )
        with torch.no_grad():
            p = net(x)
        sur = np.where(p.feasible.numpy() > 0.5, p.quality.numpy(), 0.0).reshape(A.shape)
        fe = e["maps"]["fe"]
        vmax = max(float(fe.max()), float(sur.max()))
        for ax, m, title in ((row[0], sur, "surrogate"), (row[1], fe, "FE")):
            im = ax.pcolormesh(hv, av, m, vmin=0.0, vmax=vmax, shading="auto", cmap="viridis")
            for name, (mk, col) in markers.items():
                s = e["selectors"][name]
                if s["a"] is None:  # it answered that no design holds
                    continue
                ax.plot(s["h"], s["a"], mk, color=col, ms=9, mec="w", label=name)
            o = e["fe_optimum"]
            ax.plot(o["h"], o["a"], "o", mfc="none", mec="w", ms=12, label="FE optimum")
            shape = f"a1={q['a1']:.0f} a2={q['a2']:.0f} mm e2={q['e2']:.2f}, F={q['F']:.1f} N"
            ax.set_title(
                f"{title} w_G: {shape}\nregret: surrogate {_pct(e, 'surrogate')}, "
                f"verified {_pct(e, 'surrogate_verified')}",
                fontsize=8,
            )
            ax.set_xlabel("rib spacing h (mm)")
            ax.set_ylabel("rib thickness a (mm)")
        fig.colorbar(im, ax=row.tolist(), label="w_G (0 = over-shot)")
    axes[0][1].legend(fontsize=7, loc="lower right")
    med = {k: summary[k]["median_regret"] for k in ("surrogate", "surrogate_verified", "lookup", "knn")}
    fig.suptitle(
        f"{n} held-out queries ({split} objects): median regret " + ", ".join(f"{k} {v:.2%}" for k, v in med.items()),
        fontsize=10,
        y=1.0,
    )
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path


def _pct(entry: dict, selector: str) -> str:
    return f"{entry['selectors'][selector]['regret']:.1%}"


def _log_mlflow(cfg: dict, summary: dict, files: list[Path]) -> None:
    import mlflow

    mlflow.set_tracking_uri(cfg["mlflow"]["tracking_uri"])
    mlflow.set_experiment(cfg["mlflow"]["experiment"])
    with mlflow.start_run(run_name=f"evaluate-{cfg['name']}" + _suffix(cfg, "-")):
        for sel, vals in summary.items():
            if isinstance(vals, dict):
                for k, v in vals.items():
                    mlflow.log_metric(f"select/{sel}/{k}", float(v))
        mlflow.log_metric("select/speedup_vs_fe", summary["speedup_vs_fe"])
        for f in files:
            mlflow.log_artifact(str(f))


def main() -> None:
    """Hydra entry point: `python -m surrogate.evaluate +experiment=NAME [overrides]`."""
    hydra_entry(evaluate, "surrogate.evaluate")


if __name__ == "__main__":
    main()

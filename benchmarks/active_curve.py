"""Regret and errors against FE cases spent: the active plan against Sobol plans of the same sizes.

    python benchmarks/active_curve.py [--sizes 120 512 1008 1504 2000 4096]

Run `python -m surrogate.active +experiment=tpu95a_active` and `python -m surrogate.evaluate
+experiment=tpu95a` first. Then:

- Sobol: one scrambled Sobol plan of as many cases as the largest size, with the active experiment's
  physics and forces per case (data/fe/tpu95a_sobol, generated when missing or resumed), so that the
  two plans differ only in which cases they run. For each size N, a model trained on its first N
  cases (`data.max_cases=N`, itself a Sobol plan of N) with the active job's round recipe
  (`active.round_train`), into models/tpu95a_sobol/N; a model there is kept only when it was
  trained on those N cases of that dataset with the same model and recipe.
- Active: the job's models of each round (models/tpu95a_active/rounds/round_RR: the same recipe,
  trained on rounds 0..R), at the FE cases spent by then.
- Final: models/tpu95a (3072 Sobol cases of 8 forces) and models/tpu95a_active (the active plan),
  both trained as `train` says (the cross-validated calibration, the full steps).

Every model answers the held-out queries of `surrogate.evaluate` (reports/tpu95a/selection.json:
objects drawn from the test split's object cells, which no model trains on, and forces; drawn once,
independently of any dataset's size); its choice is simulated by the FE, and its regret taken
against the FE optimum on the 41 x 41 grid recorded there. The capacity and flank errors are the
models' own test metrics. Writes reports/benchmarks/active_curve.json and active_curve.png.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from _cases import stamped
from _models import kept_or_trained
from _regrets import choice_regrets

from surrogate.data import read_manifest
from surrogate.jobs import compose_config
from surrogate.model_files import load_model
from surrogate.training_config import flatten_config

QUERIES = Path("reports/tpu95a/selection.json")
SOBOL = "tpu95a_sobol"  # the Sobol plans' name: data/fe/SOBOL, models/SOBOL/N


def sobol_model(n: int, top: int, recipe: dict) -> Path:
    """The model of the first n cases of the Sobol plan of `top` cases, trained with `recipe`
    (train.* overrides); one already there is kept when its metadata names those n cases of that
    dataset and its run's config (paths.reports/config.yaml) has the same model and training."""
    overrides = [
        f"name={SOBOL}",
        f"generate.n_cases={top}",
        f"data.max_cases={n}",
        "mlflow.registered_model=null",
        "train.progress=false",
    ]
    overrides += [f"paths.{k}={k}/{SOBOL}/{n}" for k in ("models", "reports", "checkpoints")]
    overrides += [f"{k}={json.dumps(v).replace(' ', '')}" for k, v in flatten_config(recipe, "train.").items()]
    return kept_or_trained(compose_config("+experiment=tpu95a_active", *overrides), cases=n)


def score(model: Path, queries: list[dict]) -> dict:
    """The model's regrets on the queries (its choice simulated by the FE), and its test metrics."""
    _, meta = load_model(model)
    m = meta["metrics"]
    return {
        "model": str(model),
        # models trained before their metadata counted cases: their dataset's manifest does
        "n_cases": meta["data"].get("n_cases") or read_manifest(meta["data"]["path"])["n_cases"],
        "rows": meta["data"]["rows"],
        **{k: v for k, v in choice_regrets(model, queries).items() if k != "median_search_ms"},
        "capacity_rmse_rel": m.get("test/capacity_rmse_rel"),
        "flank_rmse_rel": m.get("test/flank_rmse_rel"),
        "feasible_acc": m.get("test/feasible_acc"),
    }


def plot(curves: dict, forces: int, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    panels = [
        ("median regret on the held-out queries, %", lambda p: 100 * p["median_regret"]),
        ("choices that collapse (of the queries)", lambda p: p["collapses"]),
        ("capacity RMSE (log), test rows", lambda p: p["capacity_rmse_rel"]),
        ("flank RMSE / max deflection, %, test rows", lambda p: 100 * p["flank_rmse_rel"]),
    ]
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.8))
    sizes = sorted({p["n_cases"] for pts in curves.values() for p in pts})
    for ax, (title, value) in zip(axes, panels):
        for name, style in (("sobol", "o-"), ("active", "s-")):
            pts = curves[name]
            ax.plot([p["n_cases"] for p in pts], [value(p) for p in pts], style, label=name)
        ax.set(xscale="log", xlabel=f"FE cases (traces of {forces} forces)", title=title)
        ax.set_xticks(sizes)
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.tick_params(axis="x", labelrotation=45, labelsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[120, 512, 1008, 1504, 2000, 4096])
    parser.add_argument("--json", default="reports/benchmarks/active_curve.json", help="where to write the figures")
    args = parser.parse_args()
    queries = json.loads(QUERIES.read_text())["queries"]
    active_cfg = compose_config("+experiment=tpu95a_active")
    recipe, forces = active_cfg["active"]["round_train"], int(active_cfg["generate"]["forces_per_case"])
    rounds = sorted(Path("models/tpu95a_active/rounds").glob("round_*"))
    curves = {
        "sobol": [score(sobol_model(n, max(args.sizes), recipe), queries) for n in sorted(args.sizes)],
        "active": [score(r, queries) for r in rounds],
    }
    final = {name: score(Path(f"models/{name}"), queries) for name in ("tpu95a", "tpu95a_active")}
    for name, pts in curves.items():
        for p in pts:
            print(
                f"{name:7s} {p['n_cases']:5d} cases: regret median {100 * p['median_regret']:.2f}% p95 "
                f"{100 * p['p95_regret']:.2f}%, collapses {p['collapses']}, capacity {p['capacity_rmse_rel']:.3f}"
            )
    for name, p in final.items():
        print(
            f"final {name}: {p['n_cases']} cases, median {100 * p['median_regret']:.2f}%, p95 "
            f"{100 * p['p95_regret']:.2f}%, collapses {p['collapses']}"
        )
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    figures = {"queries": len(queries), "recipe": recipe, "forces_per_case": forces, **curves, "final": final}
    out.write_text(json.dumps(stamped(figures, [f"models/{name}" for name in final]), indent=2))
    plot(curves, forces, out.with_suffix(".png"))
    print(f"wrote {out} and {out.with_suffix('.png')}")


if __name__ == "__main__":
    main()

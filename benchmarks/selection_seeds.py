"""Selection regret over training seeds: how far one fit's choices move with its seed alone.

    python benchmarks/selection_seeds.py [--experiment tpu95a] [--seeds 0 1 2]

Run `python -m surrogate.evaluate +experiment=NAME` and `python -m surrogate.evaluate
+experiment=NAME evaluate.split=val` first: the held-out queries they drew and the FE optima they
found (reports/NAME/selection.json, selection_val.json) are the ones scored here.

For each seed S the experiment's surrogate is trained as `python train.py +experiment=NAME
train.seed=S` trains it (the seed sets the initial weights, the batches' order and the calibration's
folds; the split is the data's), into models/NAME_seeds/S, reports/NAME_seeds/S, and MLflow as a
run that moves no alias. A model already there is kept when it was trained on that dataset with the
same model and recipe. Each model's choices on the test and validation queries are simulated by the
FE and their regret taken against the recorded optima (`_regrets.choice_regrets`, as
active_curve.py and search_settings.py score), beside its test metrics. A model change read off one
fit's selection figures is to be read against this spread. Prints each seed and the median [min,
max] over the seeds; writes reports/benchmarks/selection_seeds.json.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from _cases import median_range, write_figures
from _models import kept_or_trained
from _regrets import choice_regrets

from surrogate.jobs import compose_config
from surrogate.model_files import load_model

METRICS = ("flank_rmse_rel", "quality_mae", "feasible_acc", "capacity_rmse_rel")
# Each split's queries, in reports/NAME, and the overrides of surrogate.evaluate that write them
SPLITS = {"test": ("selection.json", ""), "val": ("selection_val.json", " evaluate.split=val")}


def seed_model(experiment: str, seed: int) -> Path:
    """The experiment's model trained with train.seed=seed, in folders of its own (kept when the same fit)."""
    folder = f"{experiment}_seeds/{seed}"
    overrides = [f"train.seed={seed}", "train.progress=false", "mlflow.alias=null", "mlflow.registered_model=null"]
    overrides += [f"paths.{k}={k}/{folder}" for k in ("models", "reports", "checkpoints")]
    return kept_or_trained(compose_config(f"+experiment={experiment}", *overrides))


def held_out_queries(experiment: str, parser: argparse.ArgumentParser) -> dict[str, list[dict]]:
    """Each split's held-out queries with their FE optima, as surrogate.evaluate wrote them; the
    parser's error naming the evaluate command when a split's file is missing."""
    reports = Path("reports") / experiment
    for file, split in SPLITS.values():
        if not (reports / file).exists():
            parser.error(
                f"{reports / file} is missing: run python -m surrogate.evaluate +experiment={experiment}{split} first"
            )
    return {k: json.loads((reports / file).read_text())["queries"] for k, (file, _) in SPLITS.items()}


def fit_row(seed: int, model: str | Path, metrics: dict) -> dict:
    """A seed's row: its model folder and the model's test metrics (METRICS, from its metadata)."""
    return {"seed": seed, "model": str(model), **{k: metrics[f"test/{k}"] for k in METRICS}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", default="tpu95a")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--json", default="reports/benchmarks/selection_seeds.json")
    args = parser.parse_args()
    if any(s < 0 for s in args.seeds) or len(set(args.seeds)) < len(args.seeds):
        parser.error(f"--seeds: {args.seeds} must be distinct and at least 0")
    queries = held_out_queries(args.experiment, parser)
    rows = []
    for seed in args.seeds:
        model = seed_model(args.experiment, seed)
        row = fit_row(seed, model, load_model(model)[1]["metrics"])
        row |= {split: choice_regrets(model, q) for split, q in queries.items()}
        rows.append(row)
        print(
            f"seed {seed}: "
            + ", ".join(f"{k} {row[k]:.4g}" for k in METRICS)
            + "".join(
                f"; {split} regret median {100 * row[split]['median_regret']:.2f}% p95 "
                f"{100 * row[split]['p95_regret']:.2f}%, collapses {row[split]['collapses']}"
                for split in SPLITS
            )
        )
    print(f"over seeds {args.seeds}, median [min, max]:")
    for k in METRICS:
        print(f"  {k:20s} {median_range([r[k] for r in rows])}")
    for split in SPLITS:
        for k in ("median_regret", "p95_regret", "mean_regret"):
            print(f"  {split} {k:15s} {median_range([100 * r[split][k] for r in rows])} %")
        print(f"  {split} collapses       {[r[split]['collapses'] for r in rows]}")
    figures = {"experiment": args.experiment, "queries": {k: len(q) for k, q in queries.items()}, "rows": rows}
    write_figures(args.json, figures)


if __name__ == "__main__":
    main()

"""What the fit's length buys: held-out accuracy and fit time against the optimiser steps, over seeds.

    python benchmarks/fit_steps.py [--experiment tpu95a] [--steps 1000 2000 4000] [--seeds 0 1 2]

`make train`'s fit is the largest part of the job once the dataset exists. For each step count the
experiment's surrogate is trained as `python train.py +experiment=NAME train.steps=S` trains it, on
its dataset (built first when missing), and scored on the test split; each run's model, reports and
MLflow runs go to a temporary folder, so neither models/NAME nor mlflow.db changes. The capacity
heads train for their own budget whatever the steps (train.capacity_steps), and the fit time is the
flank and quality heads' fit and theirs after it. The capacity spread scale is not calibrated
(train.capacity_cv.folds=0): of the metrics printed here only the feasible accuracy moves with it,
and a little: the members' P(feasible) are averaged before the cut at 0.5, and the scale moves each
member's P. So a step count's feasible accuracy here can differ in its last digits from `make
train`'s at the same steps and seed. Each step count is trained once per seed (`train.seed`: the
initial weights and the batches' order; the split is the data's), and its metrics summarised as the
median and range over the seeds: how far apart two fits of the same data land, against which a
change of the recipe or the data is to be read. Runs one after the other, each on all cores: the fit
times compare within one run of this script.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from _cases import median_range, stamped

from surrogate.jobs import compose_config
from surrogate.training import run

METRICS = ("flank_rmse_rel", "quality_mae", "feasible_acc", "capacity_rmse_rel")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", default="tpu95a")
    parser.add_argument("--steps", type=int, nargs="+", default=[1000, 2000, 4000])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--json", default="reports/benchmarks/fit_steps.json")
    args = parser.parse_args()
    if any(s < 1 for s in args.steps):
        parser.error(f"--steps: {args.steps} must all be at least 1")
    if any(s < 0 for s in args.seeds) or len(set(args.seeds)) < len(args.seeds):
        parser.error(f"--seeds: {args.seeds} must be distinct and at least 0")
    rows = []
    with tempfile.TemporaryDirectory(prefix="fit_steps_") as tmp:
        for steps, seed in ((steps, seed) for seed in args.seeds for steps in args.steps):
            where = Path(tmp) / f"{steps}_{seed}"
            cfg = compose_config(
                f"+experiment={args.experiment}",
                f"train.steps={steps}",
                f"train.seed={seed}",
                "train.capacity_cv.folds=0",
                "train.progress=false",
                "mlflow.alias=null",
                f"mlflow.tracking_uri=sqlite:///{where / 'mlflow.db'}",
                f"paths.models={where / 'models'}",
                f"paths.reports={where / 'reports'}",
                f"paths.checkpoints={where / 'checkpoints'}",
            )
            results = run(cfg)
            fit_s = results["time/fit_s"] + results["time/capacity_heads_s"]  # both parts of the fit
            row = {"steps": steps, "seed": seed, "epochs": results["fit/epochs"], "fit_s": fit_s}
            row |= {k: results[f"test/{k}"] for k in METRICS}
            rows.append(row)
            print(
                f"{steps:5d} steps, seed {seed} ({row['epochs']} epochs): fit {row['fit_s']:.0f} s; "
                + ", ".join(f"{k} {row[k]:.4f}" for k in METRICS),
                flush=True,
            )
            # after each run, so that a long sweep cut short keeps what it measured
            Path(args.json).parent.mkdir(parents=True, exist_ok=True)
            Path(args.json).write_text(json.dumps(stamped({"experiment": args.experiment, "rows": rows}), indent=2))
    for steps in args.steps:
        runs = [r for r in rows if r["steps"] == steps]
        print(
            f"{steps:5d} steps over {len(runs)} seeds, median [min, max]: "
            + ", ".join(f"{k} {median_range([r[k] for r in runs])}" for k in ("fit_s", *METRICS))
        )
    print(f"figures written to {args.json}")


if __name__ == "__main__":
    main()

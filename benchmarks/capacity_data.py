"""How the capacity head's error on unseen objects falls with training data: a learning curve.

    python benchmarks/capacity_data.py [--experiment tpu95a] [--fractions 0.25 0.5 1] [--jobs 2]

The capacity head decides P(feasible), and with it how close `predict_design` dares to go to the
edge of collapse. For each fraction, fresh capacity heads (trained as training trains them: the
experiment's members, epochs, batches and optimiser; `surrogate.calibration.fit_and_predict`)
learn from that share of the training object cells (whole cells, drawn at random) and predict the
exact capacities of the test split's object cells. Prints the rms error of the log capacity
(about the relative error) over all of them, over those within 20% of their row's force (where
the best designs sit), and in the corner of the object box where the surrogate errs most
(a1 < 22 mm, e2 > 1.2: small pointed objects). Needs the experiment's dataset and its
reports/NAME/config.yaml (`make train`); the fits run `--jobs` at a time, each on one core.
"""

from __future__ import annotations

import argparse
import os
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np
import torch
import yaml

from surrogate.calibration import fit_and_predict
from surrogate.data import load_dataset
from surrogate.training import object_cells, split, to_tensors, unseen_object_rows
from surrogate.training_config import capacity_fit_settings


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", default="tpu95a")
    parser.add_argument("--fractions", type=float, nargs="+", default=[0.25, 0.5, 1.0])
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    args = parser.parse_args()
    for f in args.fractions:
        if not 0 < f <= 1:
            parser.error(f"--fractions: {f} is not in (0, 1]")
    config = Path("reports") / args.experiment / "config.yaml"
    if not config.exists():
        parser.error(f"{config} is missing: train the experiment first (make train)")
    cfg = yaml.safe_load(config.read_text())
    df = load_dataset(cfg["paths"]["dataset"])
    finger_length = float(cfg["geometry"]["L"])
    tensors = to_tensors(df, finger_length)
    box = {"object": cfg["generate"]["object"], "design": cfg["generate"]["design"]}
    parts = split(df, cfg["data"], box)
    cells = object_cells(df, cfg["data"], box)
    train = np.asarray(parts["train"])
    test = unseen_object_rows(parts)
    unseen = tensors.subset(test)
    x, log_capacity = unseen.x, unseen.log_capacity
    exact = ((unseen.capacity_exact > 0) & (unseen.not_failed > 0)).numpy()
    a, h, force, a1, a2, e2 = x.numpy().T
    near = exact & (np.abs(log_capacity.numpy() - np.log(force)) < np.log(1.2))
    corner = exact & (a1 < 22.0) & (e2 > 1.2)

    model_cfg = dict(cfg["model"]) | {"n_stations": tensors.n_stations, "finger_length": finger_length}
    kw = capacity_fit_settings(cfg, len(train))
    kw.pop("seed")  # each fit's own, below
    train_cells = np.unique(cells[train])
    np.random.default_rng(0).shuffle(train_cells)
    subsets = [train[np.isin(cells[train], train_cells[: max(1, round(f * len(train_cells)))])] for f in args.fractions]
    jobs = [(model_cfg, tensors.subset(torch.from_numpy(rows)), x, 0, kw) for rows in subsets]
    print(
        f"experiment {args.experiment}: {len(train)} training rows in {len(train_cells)} object cells; "
        f"test: {exact.sum()} exact capacities ({near.sum()} within 20% of F, {corner.sum()} in the corner)"
    )
    with ProcessPoolExecutor(max_workers=args.jobs, mp_context=get_context("spawn")) as pool:
        for f, rows, (mean, _) in zip(args.fractions, subsets, pool.map(fit_and_predict, jobs)):
            err = (mean.mean(0) - log_capacity).numpy()  # of the ensemble mean
            rms = {
                name: float(np.sqrt(np.mean(err[sel] ** 2)))
                for name, sel in (("all", exact), ("near F", near), ("corner", corner))
            }
            print(
                f"  {f:4.0%} of the cells ({len(rows)} rows): rms log-capacity error "
                + ", ".join(f"{name} {value:.4f}" for name, value in rms.items())
            )


if __name__ == "__main__":
    main()

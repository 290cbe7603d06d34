"""The capacity head's width against its error on unseen objects, over seeds.

    python benchmarks/capacity_width.py [--experiment tpu95a] [--widths 64 128 256] [--seeds 0 1 2] [--jobs 2]

The capacity head alone decides P(feasible) > 0.5 (its mean log capacity above log F), so both the
capacity error and the feasible accuracy of the test split are its. For each width
(`model.capacity_width`) and seed, fresh capacity heads are trained on the experiment's training
rows exactly as `python train.py +experiment=NAME` trains them after the fit
(`surrogate.calibration.fit_capacity_heads`, its epochs, batches, optimiser and clip), and scored
on the test split (unseen object cells and held-out designs) as the run's metrics score them.
Prints each fit, then the median and range over the seeds per width. The fits run `--jobs` at a
time, each on one core; their times compare within one run.
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import torch
from _cases import median_range, stamped

from surrogate.calibration import fit_capacity_heads
from surrogate.data import load_dataset
from surrogate.fit_numerics import denormals_flushed
from surrogate.jobs import compose_config, path_of
from surrogate.model import Surrogate
from surrogate.scores import metrics, predict_surrogate
from surrogate.training import split, to_tensors
from surrogate.training_config import capacity_fit_settings


def fit_and_score(args: tuple) -> dict:
    """One width and seed: train the capacity heads on `train`, score them on `test` (one thread)."""
    model_cfg, train, test, finger_length, kw = args
    torch.set_num_threads(1)
    torch.manual_seed(kw["seed"])
    start = time.perf_counter()
    with denormals_flushed():
        net = fit_capacity_heads(Surrogate(**model_cfg), train, **kw)
    seconds = time.perf_counter() - start
    scores = metrics(predict_surrogate(net, test.x), test, finger_length)
    return {"fit_s": seconds, "capacity_rmse_rel": scores["capacity_rmse_rel"], "feasible_acc": scores["feasible_acc"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", default="tpu95a")
    parser.add_argument("--widths", type=int, nargs="+", default=[64, 128, 256])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--json", default="reports/benchmarks/capacity_width.json")
    args = parser.parse_args()
    if any(w < 1 for w in args.widths):
        parser.error(f"--widths: {args.widths} must all be at least 1")
    if any(s < 0 for s in args.seeds):
        parser.error(f"--seeds: {args.seeds} must all be at least 0")
    cfg = compose_config(f"+experiment={args.experiment}")
    folder = path_of(cfg, "dataset")
    if not (folder / "manifest.json").exists():
        parser.error(f"{folder} has no dataset: build it first (make train)")
    df = load_dataset(folder)
    finger_length = float(cfg["geometry"]["L"])
    tensors = to_tensors(df, finger_length)
    parts = split(df, cfg["data"], {"object": cfg["generate"]["object"], "design": cfg["generate"]["design"]})
    train, test = tensors.subset(parts["train"]), tensors.subset(parts["test"])
    settings = capacity_fit_settings(cfg, len(parts["train"]))
    epochs = settings["epochs"]
    model_cfg = dict(cfg["model"]) | {"n_stations": tensors.n_stations, "finger_length": finger_length}
    runs = [(w, s) for s in args.seeds for w in args.widths]
    jobs = [(model_cfg | {"capacity_width": w}, train, test, finger_length, settings | {"seed": s}) for w, s in runs]
    n_train, n_test = len(parts["train"]), len(parts["test"])
    print(f"experiment {args.experiment}: {n_train} training rows, {epochs} epochs, {n_test} test rows")
    rows = []
    with ProcessPoolExecutor(max_workers=args.jobs, mp_context=get_context("spawn")) as pool:
        for (width, seed), out in zip(runs, pool.map(fit_and_score, jobs)):
            rows.append({"width": width, "seed": seed} | out)
            print(
                f"  width {width:4d}, seed {seed}: fit {out['fit_s']:.0f} s, capacity RMSE (log) "
                f"{out['capacity_rmse_rel']:.4f}, feasible accuracy {out['feasible_acc']:.4f}",
                flush=True,
            )
    for width in args.widths:
        mine = [r for r in rows if r["width"] == width]
        summary = ", ".join(
            f"{k} {median_range([r[k] for r in mine])}" for k in ("fit_s", "capacity_rmse_rel", "feasible_acc")
        )
        print(f"width {width:4d} over {len(mine)} seeds, median [min, max]: {summary}")
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    figures = {"experiment": args.experiment, "epochs": epochs, "rows": rows}
    Path(args.json).write_text(json.dumps(stamped(figures), indent=2))
    print(f"figures written to {args.json}")


if __name__ == "__main__":
    main()

"""What flushing float denormals to zero saves in training: fit steps and a calibration fold.

    python benchmarks/fit_denormals.py [--experiment tpu95a] [--steps 40] [--repeats 3] [--epochs 25] [--json OUT]

Training drives some activations and gradients below float32's smallest normal (1.2e-38), and
the CPU computes with those through slow microcode; `surrogate.fit_numerics.denormals_flushed`, which the
training job and the calibration folds run under, flushes them to zero. Two measurements, each
with denormals kept and flushed, each in a fresh process (the flag is set before torch starts its
threads), alternated:

- fit steps from the trained model's weights (models/NAME, where the denormals are: a fresh
  network has few), on the experiment's training batches, on all cores: the median of `--steps`
  steps after five of warm-up, `--repeats` times;
- one calibration fold: the capacity heads trained as `surrogate.calibration` trains them, for
  `--epochs` epochs on three quarters of the training object cells, on one thread, once.

Needs the experiment's dataset and model (`make train`).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import statistics
import time

from _cases import write_figures


def _training_rows(experiment: str):
    """The experiment's config and its training rows (TrainingData), split as training splits them."""
    from surrogate.data import load_dataset
    from surrogate.jobs import compose_config, path_of
    from surrogate.training_data import split, to_tensors

    cfg = compose_config(f"+experiment={experiment}")
    df = load_dataset(path_of(cfg, "dataset"))
    box = {"object": cfg["generate"]["object"], "design": cfg["generate"]["design"]}
    parts = split(df, cfg["data"], box)
    return cfg, df, box, parts, to_tensors(df, float(cfg["geometry"]["L"])).subset(parts["train"])


def _fit_steps_ms(experiment: str, flush: bool, steps: int) -> float:
    """Median ms of a fit step from the trained weights, in this (fresh) process."""
    import torch
    from torch import nn

    torch.set_flush_denormal(flush)
    from surrogate.jobs import path_of
    from surrogate.model_files import load_model
    from surrogate.module import SurrogateModule
    from surrogate.training import batch_loader

    cfg, _, _, _, train = _training_rows(experiment)
    net, _ = load_model(path_of(cfg, "models"))
    module = SurrogateModule(net.config, dict(cfg["train"]["optim"]), dict(cfg["train"]["loss_weights"]))
    module.net.load_state_dict(net.state_dict())
    module.train()
    params = list(module.parameters())
    opt = torch.optim.AdamW(params, lr=1e-4, weight_decay=1e-5, fused=True)
    times = []
    for i, batch in enumerate(batch_loader(train, cfg["data"]["batch_size"], 0)):
        if i == steps + 5:
            break
        t0 = time.perf_counter()
        loss = module.losses(batch)["total"]
        opt.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(params, 1.0)
        opt.step()
        times.append(time.perf_counter() - t0)
    return statistics.median(times[5:]) * 1e3


def _fold_s(experiment: str, flush: bool, epochs: int) -> float:
    """Seconds to train one calibration fold's capacity heads on one thread, in this process."""
    import numpy as np
    import torch

    torch.set_flush_denormal(flush)
    torch.set_num_threads(1)
    from surrogate.calibration import fit_capacity_heads
    from surrogate.jobs import path_of
    from surrogate.model import Surrogate
    from surrogate.model_files import load_model
    from surrogate.training_data import object_cells

    cfg, df, box, parts, train = _training_rows(experiment)
    net, _ = load_model(path_of(cfg, "models"))
    cells = object_cells(df, cfg["data"], box)[parts["train"]]
    kept = torch.from_numpy(~np.isin(cells, np.unique(cells)[::4]))
    torch.manual_seed(0)
    t0 = time.perf_counter()
    fit_capacity_heads(
        Surrogate(**net.config),
        train.subset(kept),
        epochs=epochs,
        batch_size=cfg["data"]["batch_size"],
        optim=dict(cfg["train"]["optim"]),
        seed=0,
        clip=cfg["trainer"].get("gradient_clip_val"),
    )
    return time.perf_counter() - t0


def _in_fresh_process(fn, *args):
    with mp.get_context("spawn").Pool(1) as pool:
        return pool.apply(fn, args)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", default="tpu95a")
    parser.add_argument("--steps", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--epochs", type=int, default=25)
    parser.add_argument("--json", default="reports/benchmarks/fit_denormals.json")
    args = parser.parse_args()
    for name in ("steps", "repeats", "epochs"):
        if getattr(args, name) < 1:
            parser.error(f"--{name}: {getattr(args, name)} must be at least 1")
    step_ms: dict[str, list[float]] = {"kept": [], "flushed": []}
    for _ in range(args.repeats):
        for label, flush in (("kept", False), ("flushed", True)):
            step_ms[label].append(_in_fresh_process(_fit_steps_ms, args.experiment, flush, args.steps))
            print(f"fit step, denormals {label}: {step_ms[label][-1]:.1f} ms", flush=True)
    fold_s = {}
    for label, flush in (("kept", False), ("flushed", True)):
        fold_s[label] = _in_fresh_process(_fold_s, args.experiment, flush, args.epochs)
        print(f"calibration fold ({args.epochs} epochs, one thread), denormals {label}: {fold_s[label]:.1f} s")
    out = {
        "experiment": args.experiment,
        "machine_cores": os.cpu_count(),
        "fit_step_ms": {k: statistics.median(v) for k, v in step_ms.items()},
        "fit_step_ms_runs": step_ms,
        "fold_epochs": args.epochs,
        "fold_s": fold_s,
    }
    step, fold = out["fit_step_ms"], out["fold_s"]
    print(
        f"flushed against kept: fit step x {step['kept'] / step['flushed']:.2f} faster (medians of {args.repeats}), "
        f"calibration fold x {fold['kept'] / fold['flushed']:.2f}"
    )
    write_figures(args.json, out, [f"models/{args.experiment}"])


if __name__ == "__main__":
    main()

"""Training: the job `python train.py +experiment=NAME` runs, as a short list of logged steps.

`run(cfg)` checks the config, makes the data if needed, fits, calibrates, tests against the
baselines, and writes the model and reports to fixed paths (models/NAME/, reports/NAME/); MLflow
gets the run, and the model is registered. The data, metrics, baselines and config checks live in
training_data, scores, baseline_fits and training_config, and are importable from here as well.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import lightning as L
import numpy as np
import pandas as pd
import torch
from torch.utils.data import BatchSampler, DataLoader, RandomSampler, SequentialSampler, TensorDataset

from .baseline_fits import fit_baselines, predict_baseline
from .calibration import cross_validated_scale, fit_capacity_heads
from .data import is_rounds_dataset, load_dataset
from .fit_numerics import denormals_flushed
from .generate import generate
from .jobs import path_of
from .model import Surrogate
from .module import SurrogateModule
from .progress import FitProgress, without_lightning_tips
from .scores import metrics, predict_surrogate
from .targets import TrainingData
from .tracking import champion_alias, hydra_job
from .training_config import NAME as NAME
from .training_config import capacity_fit_settings, check_config, sweep_folders, training_epochs
from .training_data import object_cells, split, to_tensors
from .training_data import unseen_object_rows as unseen_object_rows
from .training_record import TEST_SPLIT as TEST_SPLIT
from .training_record import log_run, register_model, save_figures, save_run, start_tracking
from .training_record import manifest_hash as manifest_hash

log = logging.getLogger(__name__)

__all__ = [
    "run",
    "training_epochs",
    "to_tensors",
    "split",
    "check_config",
    "ensure_dataset",
]


def ensure_dataset(cfg: dict) -> Path:
    """The dataset folder of this experiment, made, resumed or checked first: the generator
    refuses a folder of another plan or physics (so the config trains on the data it describes),
    redoes a chunk that fails its check, and does nothing more to a complete dataset. An
    active-learning dataset (its rounds listed in its manifest) is its own job's to make: only read."""
    folder = path_of(cfg, "dataset")
    if not is_rounds_dataset(folder):
        generate(cfg, progress=bool(cfg["train"].get("progress", True)))  # it logs what it finds and does
    return folder


def _calibrate(net: Surrogate, cfg: dict, subset: dict, train_cells: np.ndarray, model_cfg: dict) -> dict[str, float]:
    """Scale the capacity spreads: by cross-validation over the training object cells when
    train.capacity_cv.folds >= 2, else (or when too few capacities are exact) on the validation
    objects, whose scale is reported either way (capacity_scale_val)."""
    val = subset["val"]
    results = {"capacity_scale_val": net.calibrate_capacity(val.x, val.capacity, val.not_failed)}
    cv = cfg["train"].get("capacity_cv") or {}
    if cv.get("folds"):
        scale, per_fold = cross_validated_scale(
            model_cfg,
            subset["train"],
            train_cells,
            folds=cv["folds"],
            **capacity_fit_settings(cfg, len(subset["train"].x)),
            n_jobs=int(cv.get("n_jobs", 1)),
            progress=cfg["train"]["progress"],
        )
        if np.isfinite(scale):
            net.capacity_scale.fill_(scale)
            results.update({f"capacity_scale_fold{k}": v for k, v in enumerate(per_fold) if np.isfinite(v)})
        else:
            log.warning("too few exact capacities out of fold: the capacity spreads keep the validation scale")
    results["capacity_scale"] = float(net.capacity_scale)
    log.info(
        "capacity spread scale x %.3f (validation objects alone: x %.3f)",
        results["capacity_scale"],
        results["capacity_scale_val"],
    )
    return results


def run(cfg: dict) -> dict[str, float]:
    """Check the config, generate the data if needed, train, test, compare with the baselines,
    log and save. A run that fails or is interrupted is marked so in MLflow, and not registered.

    Returns the flat metrics written to reports/NAME/metrics.json.
    """
    from mlflow import MlflowClient

    check_config(cfg)
    overrides, multirun, job = hydra_job()
    if multirun:
        cfg = sweep_folders(cfg, job)
    started: dict[str, str] = {}
    try:
        return _run(cfg, overrides, multirun, started)
    except BaseException as err:
        if "run_id" in started:
            status = "KILLED" if isinstance(err, KeyboardInterrupt) else "FAILED"
            MlflowClient(started["tracking_uri"]).set_terminated(started["run_id"], status=status)
        raise


def _run(cfg: dict, overrides: list[str], multirun: bool, started: dict[str, str]) -> dict[str, float]:
    """The steps of `run`, in order; `started` gets the MLflow run's id once it is open."""
    start = time.perf_counter()
    L.seed_everything(cfg["train"]["seed"], workers=True)
    data = _load_data(cfg, start)
    module, model_cfg, loaders = _module_and_loaders(cfg, data)
    track = start_tracking(cfg, overrides, data.df, data.folder, started)
    fit = _fit(cfg, module, loaders, track.logger, data.subset["train"])
    calibrate_start = time.perf_counter()
    train_cells = object_cells(data.df, cfg["data"], data.box)[data.parts["train"]]
    results = _calibrate(fit.net, cfg, data.subset, train_cells, model_cfg)
    calibrate_time = time.perf_counter() - calibrate_start
    test_start = time.perf_counter()
    pred = _test(cfg, fit.net, data, results)
    results["time/generate_s"] = round(data.seconds, 1)
    results["time/fit_s"] = round(fit.seconds, 1)
    results["time/capacity_heads_s"] = round(fit.capacity_seconds, 1)
    results["time/calibrate_s"] = round(calibrate_time, 1)
    results["time/test_and_baselines_s"] = round(time.perf_counter() - test_start, 1)
    results.update(fit.results())
    meta, files = save_run(cfg, results, fit.net, (data.folder, data.df, data.parts), track)
    files += save_figures(pred, data.subset["test"], fit.net, path_of(cfg, "reports"))
    log_run(cfg, track, results, files)
    alias = champion_alias(cfg["mlflow"].get("alias"), overrides, multirun)
    register_model(cfg, track, fit.net, data.subset["test"], meta, results, alias)
    log.info(
        "done in %.0f s (dataset %.0f s, fit %.0f s): %s",
        time.perf_counter() - start,
        data.seconds,
        fit.seconds,
        {k: round(v, 4) for k, v in results.items() if k.startswith("test/")},
    )
    return results


# ---- the steps of `_run`, in order ----------------------------------------------------------------
@dataclass
class _Data:
    """The run's dataset: its rows, their tensors and the split."""

    folder: Path
    df: pd.DataFrame
    finger_length: float  # L, mm
    tensors: TrainingData  # of all rows
    box: dict  # generate's object and design ranges, which the split's cells cover
    parts: dict[str, np.ndarray]  # row indices of train, val, test, test_designs (`split`)
    subset: dict[str, TrainingData]  # the tensors of each part
    seconds: float  # from the start of the run to the dataset made or checked


def _load_data(cfg: dict, start: float) -> _Data:
    """Make or check the dataset, read it, and split it without leakage."""
    data_dir = ensure_dataset(cfg)
    gen_time = time.perf_counter() - start
    df = load_dataset(data_dir)
    if cfg["data"].get("max_cases") is not None:  # the plan's first cases: a Sobol plan of that size
        df = df[df["case_id"] < cfg["data"]["max_cases"]].reset_index(drop=True)
    finger_length = float(cfg["geometry"]["L"])
    tensors = to_tensors(df, finger_length)
    box = {"object": cfg["generate"]["object"], "design": cfg["generate"]["design"]}
    parts = split(df, cfg["data"], box)
    subset = {k: tensors.subset(idx) for k, idx in parts.items()}
    log.info(
        "rows: train %d, val %d, test %d (of which held-out designs %d)",
        *(len(parts[k]) for k in ("train", "val", "test", "test_designs")),
    )
    return _Data(data_dir, df, finger_length, tensors, box, parts, subset, gen_time)


def _module_and_loaders(cfg: dict, data: _Data) -> tuple[SurrogateModule, dict, dict[str, DataLoader]]:
    """The LightningModule (its scalers from the training rows), its model config, and the train
    (shuffled, seeded) and val loaders."""
    t_cfg = cfg["train"]
    model_cfg = dict(cfg["model"]) | {"n_stations": data.tensors.n_stations, "finger_length": data.finger_length}
    module = SurrogateModule(model_cfg, dict(t_cfg["optim"]), dict(t_cfg["loss_weights"]))
    module.net.fit_scalers(*data.subset["train"])
    loaders = {
        k: batch_loader(data.subset[k], cfg["data"]["batch_size"], t_cfg["seed"] if k == "train" else None)
        for k in ("train", "val")
    }
    return module, model_cfg, loaders


def batch_loader(tensors: TrainingData, batch_size: int, seed: int | None) -> DataLoader:
    """Batches of rows of `tensors`, shuffled by `seed` each epoch (in order when None).

    Each batch is one fancy index of the tensors, where a loader with batch_size collates it from
    batch_size single rows (3 ms of a 50 ms step). The batches are the same rows in the same order
    as DataLoader(TensorDataset(...), batch_size, shuffle=True, generator=seeded) gives: the
    sampler draws its permutation from the loader's generator, after the loader's own draw.
    """
    dataset = TensorDataset(*tensors)
    if seed is None:
        return DataLoader(dataset, batch_size=None, sampler=BatchSampler(SequentialSampler(dataset), batch_size, False))
    generator = torch.Generator().manual_seed(seed)
    batches = BatchSampler(RandomSampler(dataset, generator=generator), batch_size, drop_last=False)
    return DataLoader(dataset, batch_size=None, sampler=batches, generator=generator)


@dataclass
class _Fit:
    """What the fit gave: the trained network, in eval mode, and the epochs its heads come from."""

    net: Surrogate
    epochs: int
    best_epoch: int  # of the checkpoint the flank and quality heads come from
    best_score: float | None  # its val/loss, None without a checkpoint
    seconds: float  # of trainer.fit
    capacity_seconds: float  # of the capacity heads' own fit, after it

    def results(self) -> dict[str, float]:
        """The fit/ entries of the run's metrics."""
        out: dict[str, float] = {"fit/epochs": self.epochs, "fit/best_epoch": self.best_epoch}
        if self.best_score is not None:
            out["fit/best_val_loss"] = self.best_score
        return out


def _fit(cfg: dict, module: SurrogateModule, loaders: dict[str, DataLoader], logger: Any, train: TrainingData) -> _Fit:
    """Fit the flank and quality heads for `training_epochs` and take those of the best checkpoint;
    then the capacity heads alone, on the training rows, for train.capacity_steps on a schedule of
    their own (`fit_capacity_heads`, as the cross-validation trains its heads)."""
    from lightning.pytorch.callbacks import ModelCheckpoint

    t_cfg = cfg["train"]
    # Weights only: they are all the checkpoint is read back for, and the optimiser's state tripled it.
    keep_best = dict(filename="best", monitor="val/loss", mode="min", save_top_k=1, save_weights_only=True)
    checkpoint = ModelCheckpoint(dirpath=path_of(cfg, "checkpoints"), **keep_best)
    n_train = len(train.x)
    epochs = training_epochs(cfg, n_train)
    log.info("fit: %d epochs of %d training rows (batch %d)", epochs, n_train, cfg["data"]["batch_size"])
    without_lightning_tips()
    trainer = L.Trainer(
        logger=logger,
        callbacks=[checkpoint, FitProgress(t_cfg["progress"])],
        enable_progress_bar=False,
        enable_model_summary=False,
        **(cfg["trainer"] | {"max_epochs": epochs}),
    )
    fit_start = time.perf_counter()
    with denormals_flushed():  # slow microcode otherwise, where values fall that low; predictions run as users run them
        trainer.fit(module, loaders["train"], loaders["val"])
    # Lightning marks the run FINISHED when the fit ends; it is not until it is registered.
    logger.experiment.update_run(logger.run_id, status="RUNNING")
    fit_time = time.perf_counter() - fit_start
    best_epoch = epochs - 1
    if checkpoint.best_model_path:
        best = torch.load(checkpoint.best_model_path, map_location="cpu", weights_only=True)
        module.load_state_dict(best["state_dict"])
        best_epoch = int(best["epoch"])
    score = None if checkpoint.best_model_score is None else float(checkpoint.best_model_score)
    capacity_start = time.perf_counter()
    settings = capacity_fit_settings(cfg, n_train)
    log.info("capacity heads: %d epochs of the same rows", settings["epochs"])
    with denormals_flushed():
        net = fit_capacity_heads(module.net, train, **settings)
    capacity_time = time.perf_counter() - capacity_start
    log.info("capacity heads trained in %.0f s", capacity_time)
    return _Fit(net, epochs, best_epoch, score, fit_time, capacity_time)


def _test(cfg: dict, net: Surrogate, data: _Data, results: dict[str, float]) -> dict[str, np.ndarray]:
    """Add to `results` the surrogate's metrics on the test rows and on the held-out designs
    alone, then the baselines' on the test rows. Returns the surrogate's test predictions."""
    test, length = data.subset["test"], data.finger_length
    pred = predict_surrogate(net, test.x)
    results.update({f"test/{k}": v for k, v in metrics(pred, test, length).items()})
    if len(data.parts["test_designs"]):
        designs = data.subset["test_designs"]
        scores = metrics(predict_surrogate(net, designs.x), designs, length)
        results.update({f"test_designs/{k}": v for k, v in scores.items()})
    base = fit_baselines(data.subset["train"], cfg["baselines"], cfg["train"]["seed"])
    for kind in ("knn", "gp"):
        bp = predict_baseline(base[kind], base["scaler"], test.x, data.tensors.n_stations, kind)
        results.update({f"{kind}/{k}": v for k, v in metrics(bp, test, length).items()})
    return pred

"""Training: data to tensors, leak-free splits, fit, test, baselines, MLflow, the model on disk.

`run(cfg)` is what `python train.py +experiment=NAME` calls. Models and reports go to fixed
paths (models/NAME/, reports/NAME/), MLflow gets the run, and the model is registered.
"""

from __future__ import annotations

import json
import logging
import math
import re
import time
import warnings
from pathlib import Path
from typing import Any

import lightning as L
import numpy as np
import pandas as pd
import torch
from torch.utils.data import DataLoader, TensorDataset

from ._checks import finite_number, whole_number
from .calibration import cross_validated_scale
from .data import load_dataset, read_manifest
from .generate import Settings, generate, probe_ceiling, top_force
from .model import INPUTS, Surrogate
from .model_files import predict_frame, save_model
from .module import SurrogateModule
from .progress import BestCapacityEpoch, FitProgress
from .tracking import (
    champion_alias,
    hydra_job,
    log_baseline_run,
    log_dataset,
    mark_orphaned_runs,
    process_tags,
    register,
    run_name,
    set_experiment_kind,
)

log = logging.getLogger(__name__)

__all__ = [
    "run",
    "training_epochs",
    "to_tensors",
    "split",
    "check_config",
    "ensure_dataset",
]

TEST_SPLIT = "test (unseen object cells and held-out designs)"  # what the test rows are, for figures


# ---- data -----------------------------------------------------------------------------------
def to_tensors(df: pd.DataFrame, finger_length: float) -> tuple[torch.Tensor, ...]:
    """(x (N, 6), disp (N, S, 2) mm, scalars (N, 4), masks (N, 4), capacity (N, 2)) from a dataset.

    disp is the flank minus the straight flank (0, s L). Targets exist where they mean something:
    w_G for feasible grasps, the flank and stress where the force was reached (an over-shot case
    that collapsed stops short of it), the over-shot label and the force reached wherever the FE
    did not fail. capacity: the log of the largest closing force on the object (log N) and 1
    where the FE measured it (a limit point or the stroke limit on the way to F or to the probe
    force past it), 0 where it is a lower bound (the highest force reached).
    """
    x = torch.tensor(df[list(INPUTS)].to_numpy(float), dtype=torch.float32)
    flank = np.stack(df["flank"].to_numpy()) if len(df) else np.zeros((0, 64, 2))
    S = flank.shape[1]
    straight = np.stack([np.zeros(S), np.linspace(0, 1, S) * finger_length], axis=1)
    disp = np.nan_to_num(flank - straight)
    status = df["status"].to_numpy()
    valid = status != "failed"
    reached = valid & np.isclose(df["contact_force"].to_numpy(float), df["F"].to_numpy(float), rtol=5e-3)
    overshot = (status == "overshot").astype(float)
    scalars = np.column_stack([df["quality"], overshot, df["max_stress"], df["contact_force"]]).astype(float)
    masks = np.column_stack([status == "ok", valid, reached, valid]).astype(float)
    exact = valid & df["capacity_exact"].to_numpy(bool)
    bound = np.nan_to_num(df["capacity"].to_numpy(float), nan=1.0)
    capacity = np.column_stack([np.log(np.clip(bound, 1e-6, None)), exact]).astype(float)
    return (
        x,
        torch.tensor(disp, dtype=torch.float32),
        torch.tensor(np.nan_to_num(scalars), dtype=torch.float32),
        torch.tensor(masks, dtype=torch.float32),
        torch.tensor(capacity, dtype=torch.float32),
    )


def _cells(values: np.ndarray, lo: np.ndarray, hi: np.ndarray, bins: list[int]) -> np.ndarray:
    """Flat cell index of each row on a regular grid of `bins` over [lo, hi]."""
    idx = np.floor((values - lo) / np.maximum(hi - lo, 1e-12) * np.array(bins)).astype(int)
    idx = np.clip(idx, 0, np.array(bins) - 1)
    return np.ravel_multi_index(idx.T, bins)


def object_cells(df: pd.DataFrame, data_cfg: dict, box: dict) -> np.ndarray:
    """Each row's object cell (N,): a coarse grid over (a1, a2, e2) of `object_bins` over the
    box's object ranges; a named object is a cell of its own."""
    obj = df[["a1", "a2", "e2"]].to_numpy(float)
    lo = np.array([box["object"]["a1"][0], box["object"]["a2"][0], box["object"]["e2"][0]])
    hi = np.array([box["object"]["a1"][1], box["object"]["a2"][1], box["object"]["e2"][1]])
    named = df["object"].to_numpy().astype(str)
    return np.where(named != "", pd.factorize(named)[0] + 10**9, _cells(obj, lo, hi, list(data_cfg["object_bins"])))


def split(df: pd.DataFrame, data_cfg: dict, box: dict) -> dict[str, np.ndarray]:
    """Row indices of train / val / test without leakage.

    Objects are grouped into cells of a coarse grid over (a1, a2, e2) (named objects by name);
    whole cells go to test or val, so test objects are never seen in training. On top, a few cells
    of a grid over the designs (a, h) are held out: their rows go to test as "held-out designs".
    """
    rng = np.random.default_rng(data_cfg["seed"])
    cell = object_cells(df, data_cfg, box)
    groups = np.unique(cell)
    rng.shuffle(groups)
    n_test = max(1, round(data_cfg["test_objects"] * len(groups)))
    n_val = max(1, round(data_cfg["val_objects"] * len(groups)))
    test_obj = np.isin(cell, groups[:n_test])
    val_obj = np.isin(cell, groups[n_test : n_test + n_val])
    des = df[["a", "h"]].to_numpy(float)
    dlo = np.array([box["design"]["a"][0], box["design"]["h"][0]])
    dhi = np.array([box["design"]["a"][1], box["design"]["h"][1]])
    dcell = _cells(des, dlo, dhi, list(data_cfg["design_bins"]))
    dgroups = np.unique(dcell)
    rng.shuffle(dgroups)
    held_design = np.isin(dcell, dgroups[: round(data_cfg["test_designs"] * len(dgroups))])
    test = test_obj | (held_design & ~val_obj)
    val = val_obj & ~held_design
    train = ~(test | val | held_design)
    return {
        "train": np.flatnonzero(train),
        "val": np.flatnonzero(val),
        "test": np.flatnonzero(test),
        "test_designs": np.flatnonzero(held_design & ~test_obj & ~val_obj),
    }


def unseen_object_rows(parts: dict[str, np.ndarray]) -> np.ndarray:
    """The test rows of `split` whose object cells training never saw (the test split less its
    held-out designs), sorted: where generalisation to new objects is measured."""
    return np.setdiff1d(parts["test"], parts["test_designs"])


# ---- model files ----------------------------------------------------------------------------
def manifest_hash(folder: Path) -> str:
    """Identity of a dataset: its plan and physics hashes."""
    m = read_manifest(folder)
    return f"{m['plan_hash']}-{m['physics_hash']}"


# ---- metrics ----------------------------------------------------------------------------------
def metrics(pred: dict[str, np.ndarray], true: tuple[torch.Tensor, ...], finger_length: float) -> dict[str, float]:
    """Test metrics of predictions {'disp' (N,S,2), 'quality', 'feasible' (N,) probability, ...}.

    flank_rmse_mm: RMSE over stations and both coordinates where the flank is defined;
    flank_rmse_rel: that over the mean max deflection of the same rows; quality_mae: mean |error|
    of w_G over feasible rows (an over-shot grasp scores 0 by definition: feasible_acc measures
    that part); feasible_acc: accuracy of P(feasible) > 0.5 where the FE did not fail;
    feasible_brier: the mean squared error of that probability; capacity_rmse_rel: RMSE of the
    log capacity (a relative error) where the FE measured it.
    """
    x, disp, scalars, masks, capacity = (t.numpy() for t in true)
    m_flank, m_q, m_valid = masks[:, 2] > 0, masks[:, 0] > 0, masks[:, 1] > 0
    err = pred["disp"][m_flank] - disp[m_flank]
    rmse = float(np.sqrt(np.mean(err**2))) if m_flank.any() else float("nan")
    d = float(np.mean(np.max(np.linalg.norm(disp[m_flank], axis=2), axis=1))) if m_flank.any() else float("nan")
    feasible_true = scalars[:, 1] < 0.5
    out = {
        "flank_rmse_mm": rmse,
        "flank_rmse_rel": rmse / d,
        "quality_mae": float(np.mean(np.abs(pred["quality"][m_q] - scalars[m_q, 0]))),
        "feasible_acc": float(np.mean((pred["feasible"][m_valid] > 0.5) == feasible_true[m_valid])),
        "feasible_brier": float(np.mean((pred["feasible"][m_valid] - feasible_true[m_valid]) ** 2)),
        "max_stress_mae_mpa": float(np.mean(np.abs(pred["max_stress"][m_flank] - scalars[m_flank, 2]))),
        "contact_force_mae_n": float(np.mean(np.abs(pred["contact_force"][m_valid] - scalars[m_valid, 3]))),
        "n": int(len(x)),
    }
    exact = (capacity[:, 1] > 0) & m_valid
    if "capacity" in pred and exact.any():
        out["capacity_rmse_rel"] = float(np.sqrt(np.mean((np.log(pred["capacity"][exact]) - capacity[exact, 0]) ** 2)))
    return out


def predict_surrogate(net: Surrogate, x: torch.Tensor, batch: int = 4096) -> dict[str, np.ndarray]:
    outs = []
    with torch.no_grad():
        for i in range(0, len(x), batch):
            outs.append(net(x[i : i + batch]))
    cat = {
        k: torch.cat([getattr(o, k) for o in outs]).numpy()
        for k in ("flank", "quality", "feasible", "max_stress", "contact_force", "capacity")
    }
    cat["disp"] = cat.pop("flank") - net.straight.numpy()
    return cat


# ---- baselines --------------------------------------------------------------------------------
def fit_baselines(train: tuple[torch.Tensor, ...], cfg: dict, seed: int) -> dict[str, Any]:
    """k-nearest neighbours and a Gaussian process on the same normalised inputs and split."""
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
    from sklearn.neighbors import KNeighborsClassifier, KNeighborsRegressor
    from sklearn.preprocessing import StandardScaler

    x, disp, scalars, masks, _ = (t.numpy().astype(float) for t in train)
    scaler = StandardScaler().fit(x)
    z = scaler.transform(x)
    mf, mq, mv = masks[:, 2] > 0, masks[:, 0] > 0, masks[:, 1] > 0
    flat = disp.reshape(len(x), -1)
    k = int(cfg["knn_k"])
    knn = {
        "disp": KNeighborsRegressor(k, weights="distance").fit(z[mf], flat[mf]),
        "quality": KNeighborsRegressor(k, weights="distance").fit(z[mq], scalars[mq, 0]),
        "feasible": KNeighborsClassifier(k, weights="distance").fit(z[mv], scalars[mv, 1] < 0.5),
        "max_stress": KNeighborsRegressor(k, weights="distance").fit(z[mf], scalars[mf, 2]),
        "contact_force": KNeighborsRegressor(k, weights="distance").fit(z[mv], scalars[mv, 3]),
    }
    rng = np.random.default_rng(seed)

    def gp(mask: np.ndarray, y: np.ndarray) -> GaussianProcessRegressor:
        # Exact GPs are cubic in the points: learn the kernel (ARD RBF + noise) on a few hundred,
        # then condition on up to gp_max_points with the kernel fixed.
        idx = rng.permutation(np.flatnonzero(mask))
        fit_idx, all_idx = idx[: int(cfg["gp_kernel_points"])], idx[: int(cfg["gp_max_points"])]
        kernel = ConstantKernel(1.0) * RBF(
            length_scale=np.ones(z.shape[1]), length_scale_bounds=(1e-2, 1e3)
        ) + WhiteKernel(1e-3, noise_level_bounds=(1e-10, 1.0))
        with warnings.catch_warnings():  # a hyperparameter at its bound is fine for a baseline
            warnings.simplefilter("ignore", ConvergenceWarning)
            learned = GaussianProcessRegressor(kernel, normalize_y=True, random_state=seed).fit(z[fit_idx], y[fit_idx])
        return GaussianProcessRegressor(learned.kernel_, normalize_y=True, optimizer=None).fit(z[all_idx], y[all_idx])

    gps = {
        "disp": gp(mf, flat),
        "quality": gp(mq, scalars[:, 0]),
        "feasible": gp(mv, (scalars[:, 1] < 0.5).astype(float)),  # regression on the label, cut at 0.5
        "max_stress": gp(mf, scalars[:, 2]),
        "contact_force": gp(mv, scalars[:, 3]),
    }
    return {"scaler": scaler, "knn": knn, "gp": gps}


def predict_baseline(models: dict, scaler: Any, x: torch.Tensor, n_stations: int, kind: str) -> dict[str, np.ndarray]:
    z = scaler.transform(x.numpy().astype(float))
    out = {"disp": models["disp"].predict(z).reshape(len(z), n_stations, 2)}
    for key in ("quality", "max_stress", "contact_force"):
        out[key] = models[key].predict(z)
    out["feasible"] = models["feasible"].predict_proba(z)[:, 1] if kind == "knn" else models["feasible"].predict(z)
    return out


# ---- the job ------------------------------------------------------------------------------------
def training_epochs(cfg: dict, n_train: int) -> int:
    """Epochs of the fit: trainer.max_epochs when set, else enough for train.steps optimiser steps
    over n_train rows in batches of data.batch_size (so that the budget follows the data)."""
    fixed = cfg["trainer"].get("max_epochs")
    if fixed is not None:
        if not whole_number(fixed) or fixed < 1:
            raise ValueError(f"trainer.max_epochs = {fixed!r}: must be an integer >= 1, or null to follow train.steps")
        return fixed
    steps = cfg["train"].get("steps")
    if not whole_number(steps) or steps < 1:
        raise ValueError(f"train.steps = {steps!r}: must be an integer >= 1 (optimiser steps of the fit)")
    batches = max(1, math.ceil(n_train / int(cfg["data"]["batch_size"])))
    return max(1, math.ceil(steps / batches))


def ensure_dataset(cfg: dict) -> Path:
    """The dataset folder of this experiment, made, resumed or checked first: the generator
    refuses a folder of another plan or physics (so the config trains on the data it describes),
    redoes a chunk that fails its check, and does nothing more to a complete dataset."""
    generate(cfg, progress=bool(cfg["train"].get("progress", True)))  # it logs what it finds and does
    return Path(cfg["generate"]["out"])


def _flatten(d: dict, prefix: str = "") -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            flat.update(_flatten(v, key + "."))
        else:
            flat[key] = v if isinstance(v, (int, float, str, bool)) or v is None else json.dumps(v)
    return flat


def _calibrate(
    net: Surrogate, cfg: dict, subset: dict, train_cells: np.ndarray, model_cfg: dict, epochs: int, stop_after: int
) -> dict[str, float]:
    """Scale the capacity spreads: by cross-validation over the training object cells when
    train.capacity_cv.folds >= 2, else (or when too few capacities are exact) on the validation
    objects, whose scale is reported either way (capacity_scale_val)."""
    val_x, *_, val_masks, val_capacity = subset["val"]
    results = {"capacity_scale_val": net.calibrate_capacity(val_x, val_capacity, val_masks[:, 1])}
    cv = cfg["train"].get("capacity_cv") or {}
    if cv.get("folds"):
        scale, per_fold = cross_validated_scale(
            model_cfg,
            subset["train"],
            train_cells,
            folds=cv["folds"],
            epochs=epochs,
            stop_after=stop_after or None,
            batch_size=cfg["data"]["batch_size"],
            optim=dict(cfg["train"]["optim"]),
            seed=cfg["train"]["seed"],
            clip=cfg["trainer"].get("gradient_clip_val"),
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


NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")  # an experiment name: one folder under models/, reports/


def check_config(cfg: dict) -> None:
    """Refuse, before any work, a name that is no plain folder name and settings that train
    nothing (the generate, material, geometry and grasp groups are checked against the dataset by
    the generator). ValueError naming the key, the value and what is allowed."""
    name = cfg.get("name")
    if not (isinstance(name, str) and NAME.fullmatch(name) and ".." not in name):
        raise ValueError(f"name = {name!r}: must be a plain folder name (letters, digits, _ . -), e.g. tpu95a")
    model, optim = cfg["model"], cfg["train"]["optim"]
    checks = [
        ("model.width", model.get("width"), 1),
        ("model.depth", model.get("depth"), 1),
        ("model.ensemble", model.get("ensemble"), 1),
        ("data.batch_size", cfg["data"].get("batch_size"), 1),
    ]
    for key, value, least in checks:
        if not (whole_number(value) and value >= least):
            raise ValueError(f"{key} = {value!r}: must be an integer >= {least}")
    for key, value, ok, allowed in (
        ("train.optim.lr", optim.get("lr"), lambda v: v > 0, "> 0"),
        ("train.optim.weight_decay", optim.get("weight_decay"), lambda v: v >= 0, ">= 0"),
        *((f"train.loss_weights.{k}", v, lambda v: v >= 0, ">= 0") for k, v in cfg["train"]["loss_weights"].items()),
    ):
        if not (finite_number(value) and ok(value)):
            raise ValueError(f"{key} = {value!r}: must be a finite number {allowed}")
    training_epochs(cfg, 1)  # trainer.max_epochs or train.steps


def sweep_folders(cfg: dict, job: str) -> dict:
    """cfg with the model, report and checkpoint folders of one job of a sweep under
    NAME/sweep/JOB (job: its number and overrides), so that its jobs do not overwrite each other."""
    t = dict(cfg["train"])
    for key in ("model_dir", "report_dir", "checkpoint_dir"):
        t[key] = str(Path(t[key]) / "sweep" / job)
    return cfg | {"train": t}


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
    import mlflow
    from lightning.pytorch.callbacks import ModelCheckpoint
    from lightning.pytorch.loggers import MLFlowLogger

    start = time.perf_counter()
    name = cfg["name"]
    t_cfg, d_cfg = cfg["train"], cfg["data"]
    L.seed_everything(t_cfg["seed"], workers=True)
    data_dir = ensure_dataset(cfg)
    gen_time = time.perf_counter() - start
    df = load_dataset(data_dir)
    finger_length = float(cfg["geometry"]["L"])
    tensors = to_tensors(df, finger_length)
    box = {"object": cfg["generate"]["object"], "design": cfg["generate"]["design"]}
    parts = split(df, d_cfg, box)
    subset = {k: tuple(t[idx] for t in tensors) for k, idx in parts.items()}
    log.info(
        "rows: train %d, val %d, test %d (of which held-out designs %d)",
        *(len(parts[k]) for k in ("train", "val", "test", "test_designs")),
    )

    model_cfg = dict(cfg["model"]) | {"n_stations": int(tensors[1].shape[1]), "finger_length": finger_length}
    module = SurrogateModule(model_cfg, dict(t_cfg["optim"]), dict(t_cfg["loss_weights"]))
    module.net.fit_scalers(*subset["train"])
    loaders = {
        k: DataLoader(
            TensorDataset(*subset[k]),
            batch_size=d_cfg["batch_size"],
            shuffle=(k == "train"),
            generator=torch.Generator().manual_seed(t_cfg["seed"]) if k == "train" else None,
        )
        for k in ("train", "val")
    }

    ml = cfg["mlflow"]
    mlflow.set_tracking_uri(ml["tracking_uri"])
    title = run_name(name, overrides)
    logger = MLFlowLogger(
        experiment_name=ml["experiment"],
        tracking_uri=ml["tracking_uri"],
        run_name=title,
        log_model=False,
        tags={"role": "surrogate", "overrides": " ".join(overrides)} | process_tags(),
    )
    logger.log_hyperparams(_flatten(cfg))
    started.update(run_id=logger.run_id, tracking_uri=ml["tracking_uri"])
    mark_orphaned_runs(logger.experiment, logger.experiment_id, logger.run_id)
    set_experiment_kind(logger.experiment, logger.experiment_id)
    dataset = log_dataset(logger.run_id, df, str(data_dir), manifest_hash(data_dir), data_dir.name)
    ckpt_dir = Path(t_cfg["checkpoint_dir"])
    # The checkpoint follows the flank and quality heads; the capacity heads keep their own best epoch.
    checkpoint = ModelCheckpoint(dirpath=ckpt_dir, filename="best", monitor="val/loss_heads", mode="min", save_top_k=1)
    best_capacity = BestCapacityEpoch()
    epochs = training_epochs(cfg, len(parts["train"]))
    log.info("fit: %d epochs of %d training rows (batch %d)", epochs, len(parts["train"]), d_cfg["batch_size"])
    trainer = L.Trainer(
        logger=logger,
        callbacks=[checkpoint, best_capacity, FitProgress(t_cfg["progress"])],
        enable_progress_bar=False,
        enable_model_summary=False,
        **(cfg["trainer"] | {"max_epochs": epochs}),
    )
    fit_start = time.perf_counter()
    trainer.fit(module, loaders["train"], loaders["val"])
    # Lightning marks the run FINISHED when the fit ends; it is not until it is registered.
    logger.experiment.update_run(logger.run_id, status="RUNNING")
    fit_time = time.perf_counter() - fit_start
    best_epoch = epochs - 1
    if checkpoint.best_model_path:
        best = torch.load(checkpoint.best_model_path, map_location="cpu", weights_only=True)
        module.load_state_dict(best["state_dict"])
        best_epoch = int(best["epoch"])
    best_capacity.restore(module)
    log.info("capacity heads from epoch %d of %d (their best on validation)", best_capacity.best_epoch, epochs)
    net = module.net.eval()
    calibrate_start = time.perf_counter()
    results = _calibrate(
        net, cfg, subset, object_cells(df, d_cfg, box)[parts["train"]], model_cfg, epochs, best_capacity.best_epoch
    )
    calibrate_time = time.perf_counter() - calibrate_start
    test_start = time.perf_counter()

    pred = predict_surrogate(net, subset["test"][0])
    results.update({f"test/{k}": v for k, v in metrics(pred, subset["test"], finger_length).items()})
    if len(parts["test_designs"]):
        pd_ = predict_surrogate(net, subset["test_designs"][0])
        results.update({f"test_designs/{k}": v for k, v in metrics(pd_, subset["test_designs"], finger_length).items()})
    base = fit_baselines(subset["train"], cfg["baselines"], t_cfg["seed"])
    for kind in ("knn", "gp"):
        bp = predict_baseline(base[kind], base["scaler"], subset["test"][0], int(tensors[1].shape[1]), kind)
        results.update({f"{kind}/{k}": v for k, v in metrics(bp, subset["test"], finger_length).items()})
    results["time/generate_s"] = round(gen_time, 1)
    results["time/fit_s"] = round(fit_time, 1)
    results["time/calibrate_s"] = round(calibrate_time, 1)
    results["time/test_and_baselines_s"] = round(time.perf_counter() - test_start, 1)
    results["fit/epochs"] = epochs
    results["fit/best_epoch"] = best_epoch
    if checkpoint.best_model_score is not None:
        results["fit/best_val_loss_heads"] = float(checkpoint.best_model_score)
    results["fit/capacity_epoch"] = best_capacity.best_epoch

    report_dir = Path(t_cfg["report_dir"])
    report_dir.mkdir(parents=True, exist_ok=True)
    (report_dir / "metrics.json").write_text(json.dumps(results, indent=2))
    model_dir = Path(t_cfg["model_dir"])
    box = {"design": cfg["generate"]["design"], "force": cfg["generate"]["force"], "object": cfg["generate"]["object"]}
    plan = Settings.from_config(cfg["generate"])
    meta = {
        "name": name,
        "data": {
            "path": str(data_dir),
            "manifest_hash": manifest_hash(data_dir),
            "rows": len(df),
            "split": {k: int(len(v)) for k, v in parts.items()},
        },
        "input_ranges": box,
        # The traces probed each finger's capacity up to here (N); beyond it P(feasible) is extrapolation.
        "capacity_ceiling": probe_ceiling(plan) or top_force(plan),
        "inputs": list(INPUTS),
        "material": cfg["material"],
        "geometry": cfg["geometry"],
        "grasp": cfg.get("grasp", {}),
        "metrics": results,
        "mlflow_run_id": logger.run_id,
        "mlflow_run_name": title,
    }
    model_file = save_model(net, model_dir, meta)

    from .plotting import flank_examples, parity_plots

    plots = [
        parity_plots(pred, subset["test"], report_dir / "parity.png", split=TEST_SPLIT),
        flank_examples(pred, subset["test"], net.straight.numpy(), report_dir / "flanks.png", split=TEST_SPLIT),
    ]
    client = logger.experiment
    baselines = ("knn/", "gp/")  # logged as runs of their own, under the surrogate's metric names
    for k, v in results.items():
        if not k.startswith(baselines):
            client.log_metric(logger.run_id, k, float(v))
    for kind in ("knn", "gp"):
        own = {f"test/{k.removeprefix(kind + '/')}": v for k, v in results.items() if k.startswith(f"{kind}/")}
        log_baseline_run(logger.experiment_id, title, kind, own, dataset, logger.run_id)
    import yaml

    cfg_file = report_dir / "config.yaml"
    cfg_file.write_text(yaml.safe_dump(cfg, sort_keys=False))
    for f in [cfg_file, report_dir / "metrics.json", model_file, model_dir / "metadata.json", *plots]:
        client.log_artifact(logger.run_id, str(f))
    example = pd.DataFrame(subset["test"][0][:5].numpy().astype(float), columns=list(INPUTS))
    version = register(
        logger.run_id,
        str(model_dir),
        ml["registered_model"],
        example,
        predict_frame(net, example),
        alias=champion_alias(ml.get("alias"), overrides, multirun),
        description=f"{title}: dataset {meta['data']['path']} ({meta['data']['manifest_hash']}, {len(df)} rows); "
        + ", ".join(f"{k} {v:.4g}" for k, v in results.items() if k.startswith("test/") and k != "test/n"),
    )
    log.info("model %s version %s (run %s)", ml["registered_model"], version, title)
    client.set_terminated(logger.run_id, status="FINISHED")  # complete: registered and all logged
    log.info(
        "done in %.0f s (dataset %.0f s, fit %.0f s): %s",
        time.perf_counter() - start,
        gen_time,
        fit_time,
        {k: round(v, 4) for k, v in results.items() if k.startswith("test/")},
    )
    return results

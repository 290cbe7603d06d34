"""What a training run leaves behind: its MLflow run, metrics.json, the model file with its
metadata, the test figures, and the registered model version."""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .data import read_manifest
from .generate import Settings, probe_ceiling, top_force
from .jobs import path_of
from .model import INPUTS, Surrogate
from .model_files import predict_frame, save_model
from .simulate import FE_REVISION
from .targets import TrainingData
from .tracking import (
    artifact_location,
    log_baseline_run,
    log_dataset,
    mark_orphaned_runs,
    process_tags,
    register,
    run_name,
    set_experiment_kind,
)
from .training_config import flatten_config

log = logging.getLogger(__name__)

__all__ = ["TEST_SPLIT", "Tracking", "manifest_hash", "start_tracking", "save_run", "save_figures", "log_run"]
__all__ += ["register_model", "same_fit", "fit_differences"]

FIT_SECTIONS = ("model", "train", "trainer", "data")  # what decides a fit, given its dataset

TEST_SPLIT = "test (unseen object cells and held-out designs)"  # what the test rows are, for figures


def manifest_hash(folder: Path) -> str:
    """Identity of a dataset: its plan and physics hashes."""
    m = read_manifest(folder)
    return f"{m['plan_hash']}-{m['physics_hash']}"


def same_fit(cfg: dict) -> bool:
    """Whether the run in paths.reports (its config.yaml, which `log_run` writes) had cfg's model,
    train, trainer and data settings, progress bars aside: a model kept rather than trained again
    must be the one cfg would train."""
    import yaml

    ran = path_of(cfg, "reports") / "config.yaml"
    return ran.exists() and not fit_differences(yaml.safe_load(ran.read_text()) or {}, cfg)


def fit_differences(ran: dict, cfg: dict) -> list[str]:
    """The sections of FIT_SECTIONS in which the config `ran` differs from `cfg`, progress bars aside."""

    def fit(c: dict, section: str) -> dict:
        return {k: v for k, v in (c.get(section) or {}).items() if k != "progress"}

    return [s for s in FIT_SECTIONS if fit(ran, s) != fit(cfg, s)]


@dataclass
class Tracking:
    """A run's MLflow side: the Lightning logger (an MLFlowLogger), the run's title and the dataset
    logged as its input."""

    logger: Any
    title: str
    dataset: Any


def start_tracking(cfg: dict, overrides: list[str], df: pd.DataFrame, folder: Path, started: dict) -> Tracking:
    """Open the MLflow run with the flat config as its parameters and the dataset in `folder` as
    its input; mark the runs of dead processes killed. Puts run_id and tracking_uri in `started`."""
    import mlflow
    from lightning.pytorch.loggers import MLFlowLogger

    ml = cfg["mlflow"]
    mlflow.set_tracking_uri(ml["tracking_uri"])
    title = run_name(cfg["name"], overrides)
    logger = MLFlowLogger(
        experiment_name=ml["experiment"],
        tracking_uri=ml["tracking_uri"],
        artifact_location=artifact_location(ml["tracking_uri"], ml["experiment"]),  # when it makes the experiment
        run_name=title,
        log_model=False,
        # ml["tags"]: an active-learning round's (its parent run, the round, the FE cases so far)
        tags={"role": "surrogate", "overrides": " ".join(overrides)} | process_tags() | dict(ml.get("tags") or {}),
    )
    logger.log_hyperparams(flatten_config(cfg))
    started.update(run_id=logger.run_id, tracking_uri=ml["tracking_uri"])
    mark_orphaned_runs(logger.experiment, logger.experiment_id, logger.run_id)
    set_experiment_kind(logger.experiment, logger.experiment_id)
    dataset = log_dataset(logger.run_id, df, str(folder), manifest_hash(folder), folder.name)
    return Tracking(logger, title, dataset)


def save_run(
    cfg: dict,
    results: dict[str, float],
    net: Surrogate,
    data: tuple[Path, pd.DataFrame, dict[str, np.ndarray]],
    track: Tracking,
) -> tuple[dict, list[Path]]:
    """Write reports/NAME/metrics.json and the model with its metadata (models/NAME/).

    data: the dataset's folder, its rows and the split's row indices. Returns the metadata and
    the files written: metrics.json, the model file, metadata.json."""
    folder, df, parts = data
    report_dir = path_of(cfg, "reports")
    report_dir.mkdir(parents=True, exist_ok=True)
    # fe_revision: the FE the rows came from (generate refuses a dataset of another): see report.stale_note
    (report_dir / "metrics.json").write_text(json.dumps(results | {"fe_revision": FE_REVISION}, indent=2))
    model_dir = path_of(cfg, "models")
    box = {"design": cfg["generate"]["design"], "force": cfg["generate"]["force"], "object": cfg["generate"]["object"]}
    plan = Settings.from_config(cfg["generate"])
    meta = {
        "name": cfg["name"],
        "data": {
            "path": str(folder),
            "manifest_hash": manifest_hash(folder),
            "rows": len(df),
            "n_cases": int(df["case_id"].nunique()),  # FE traces: a case's rows are one trace's forces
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
        "mlflow_run_id": track.logger.run_id,
        "mlflow_run_name": track.title,
    }
    model_file = save_model(net, model_dir, meta)
    return meta, [report_dir / "metrics.json", model_file, model_dir / "metadata.json"]


def save_figures(pred: dict[str, np.ndarray], test: TrainingData, net: Surrogate, report_dir: Path) -> list[Path]:
    """The parity plots and example flanks of the test rows, in report_dir."""
    from .plotting import flank_examples, parity_plots

    return [
        parity_plots(pred, test, report_dir / "parity.png", split=TEST_SPLIT),
        flank_examples(pred, test, net.straight.numpy(), report_dir / "flanks.png", split=TEST_SPLIT),
    ]


def log_run(cfg: dict, track: Tracking, results: dict[str, float], files: list[Path]) -> None:
    """Log the results to the run (the baselines' as runs of their own), then the config
    (written to reports/NAME/config.yaml) and `files` as its artifacts."""
    import yaml

    logger, client = track.logger, track.logger.experiment
    baselines = ("knn/", "gp/")  # logged as runs of their own, under the surrogate's metric names
    for k, v in results.items():
        if not k.startswith(baselines):
            client.log_metric(logger.run_id, k, float(v))
    for kind in ("knn", "gp"):
        own = {f"test/{k.removeprefix(kind + '/')}": v for k, v in results.items() if k.startswith(f"{kind}/")}
        log_baseline_run(logger.experiment_id, track.title, kind, own, track.dataset, logger.run_id)
    cfg_file = path_of(cfg, "reports") / "config.yaml"
    cfg_file.write_text(yaml.safe_dump(cfg, sort_keys=False))
    for f in [cfg_file, *files]:
        client.log_artifact(logger.run_id, str(f))


def register_model(
    cfg: dict, track: Tracking, net: Surrogate, test: TrainingData, meta: dict, results: dict, alias: str | None
) -> None:
    """Register the run's model (five test rows as its input example) under `alias`, then mark
    the run FINISHED: complete, registered and all logged."""
    ml = cfg["mlflow"]
    if not ml.get("registered_model"):  # an active-learning round's model: kept, not registered
        track.logger.experiment.set_terminated(track.logger.run_id, status="FINISHED")
        return
    example = pd.DataFrame(test.x[:5].numpy().astype(float), columns=list(INPUTS))
    version = register(
        track.logger.run_id,
        str(path_of(cfg, "models")),
        ml["registered_model"],
        example,
        predict_frame(net, example),
        alias=alias,
        description=f"{track.title}: dataset {meta['data']['path']} ({meta['data']['manifest_hash']}, "
        f"{meta['data']['rows']} rows); "
        + ", ".join(f"{k} {v:.4g}" for k, v in results.items() if k.startswith("test/") and k != "test/n"),
    )
    log.info("model %s version %s (run %s)", ml["registered_model"], version, track.title)
    track.logger.experiment.set_terminated(track.logger.run_id, status="FINISHED")

"""The checks and derived values of a training config: refused settings, the epochs, a sweep job's folders."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

from ._checks import finite_number, whole_number
from .jobs import PATHS, path_of
from .networks import SCALARS

__all__ = ["NAME", "check_config", "training_epochs", "capacity_fit_settings", "sweep_folders", "flatten_config"]

LOSSES = ("flank", *SCALARS)  # what train.loss_weights weighs
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")  # an experiment name: one folder under models/, reports/


def training_epochs(cfg: dict, n_train: int, budget: str = "steps") -> int:
    """Epochs of the fit: trainer.max_epochs when set, else enough for train.BUDGET optimiser steps
    over n_train rows in batches of data.batch_size (so that the budget follows the data). budget:
    "steps" for the flank and quality heads' fit, "capacity_steps" for the capacity heads'."""
    fixed = cfg["trainer"].get("max_epochs")
    if fixed is not None:
        if not whole_number(fixed) or fixed < 1:
            raise ValueError(f"trainer.max_epochs = {fixed!r}: must be an integer >= 1, or null to follow train.steps")
        return fixed
    steps = cfg["train"].get(budget)
    if not whole_number(steps) or steps < 1:
        raise ValueError(f"train.{budget} = {steps!r}: must be an integer >= 1 (optimiser steps of the fit)")
    batches = max(1, math.ceil(n_train / int(cfg["data"]["batch_size"])))
    return max(1, math.ceil(steps / batches))


def capacity_fit_settings(cfg: dict, n_train: int) -> dict[str, Any]:
    """The keyword arguments of `calibration.fit_capacity_heads` for n_train rows: epochs for
    train.capacity_steps, and the batches, optimiser, seed and gradient clip of the rest of the fit,
    so that the real heads and the cross-validated ones train alike."""
    return {
        "epochs": training_epochs(cfg, n_train, "capacity_steps"),
        "batch_size": int(cfg["data"]["batch_size"]),
        "optim": dict(cfg["train"]["optim"]),
        "seed": int(cfg["train"]["seed"]),
        "clip": cfg["trainer"].get("gradient_clip_val"),
    }


def check_config(cfg: dict) -> None:
    """Refuse, before any work, a name that is no plain folder name and settings that train
    nothing (the generate, material, geometry and grasp groups are checked against the dataset by
    the generator). ValueError naming the key, the value and what is allowed."""
    name = cfg.get("name")
    if not (isinstance(name, str) and NAME.fullmatch(name) and ".." not in name):
        raise ValueError(f"name = {name!r}: must be a plain folder name (letters, digits, _ . -), e.g. tpu95a")
    for key in PATHS:
        path_of(cfg, key)  # every folder of the paths group named
    model, optim = cfg["model"], cfg["train"]["optim"]
    checks = [
        ("model.width", model.get("width"), 1),
        ("model.depth", model.get("depth"), 1),
        ("model.ensemble", model.get("ensemble"), 1),
        *((f"model.{k}", model[k], 1) for k in ("head_width", "capacity_width") if model.get(k) is not None),
        ("data.batch_size", cfg["data"].get("batch_size"), 1),
        *((f"train.{k}", cfg["train"].get(k), 1) for k in ("steps", "capacity_steps")),  # unused with max_epochs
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
    unknown = sorted(set(cfg["train"]["loss_weights"]) - set(LOSSES))
    if unknown:
        # capacity among them: its heads are trained apart, on their own likelihood alone
        raise ValueError(f"train.loss_weights: {unknown} weigh no loss of the fit; the losses are {list(LOSSES)}")
    training_epochs(cfg, 1)  # trainer.max_epochs


def sweep_folders(cfg: dict, job: str) -> dict:
    """cfg with the model, report and checkpoint folders of one job of a sweep under
    NAME/sweep/JOB (job: its number and overrides), so that its jobs do not overwrite each other."""
    paths = dict(cfg["paths"])
    for key in ("models", "reports", "checkpoints"):
        paths[key] = str(Path(paths[key]) / "sweep" / job)
    return cfg | {"paths": paths}


def flatten_config(d: dict, prefix: str = "") -> dict[str, Any]:
    """A nested config as MLflow parameters: dotted keys, plain values, anything else as JSON."""
    flat: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            flat.update(flatten_config(v, key + "."))
        else:
            flat[key] = v if isinstance(v, (int, float, str, bool)) or v is None else json.dumps(v)
    return flat

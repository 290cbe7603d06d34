"""The surrogate on disk and the table it serves: a weights-only file that carries what its answers
rest on, its metadata beside it, and predictions as the flat table MLflow serves.

torch only (no Lightning): a design query loads models through this module.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import torch

from ._files import atomic_path, atomic_write_text, read_json
from .model import INPUTS, SCALARS, Surrogate

__all__ = [
    "CHECKPOINT_FORMAT",
    "TRUSTED_META",
    "ModelFileError",
    "save_model",
    "load_model",
    "trained_physics",
    "predict_frame",
]

CHECKPOINT_FORMAT = "finray-surrogate/3"  # bump when the tensors, inputs or embedded metadata change meaning


class ModelFileError(ValueError):
    """A model file that is not ours, of another schema, or made from another dataset."""


# What a model's answers rest on: kept inside the weights-only file, so that an edited or deleted
# metadata.json cannot change the ranges a query is checked against or the physics verify runs.
TRUSTED_META = ("name", "data", "input_ranges", "capacity_ceiling", "inputs", "material", "geometry", "grasp")


def save_model(net: Surrogate, folder: Path, meta: dict) -> Path:
    """Write folder/surrogate.pt (tensors and plain values only, the TRUSTED_META part of meta
    inside as JSON) and folder/metadata.json (all of meta, for people and tools to read)."""
    folder.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": CHECKPOINT_FORMAT,
        "config": net.config,
        "state_dict": net.state_dict(),
        "inputs": list(INPUTS),
        "scalars": list(SCALARS),
        "manifest_hash": meta["data"]["manifest_hash"],
        "meta": json.dumps({k: meta[k] for k in TRUSTED_META if k in meta}, default=str),
    }
    path = folder / "surrogate.pt"
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)
    atomic_write_text(folder / "metadata.json", json.dumps(meta, indent=2, default=str))
    return path


def load_model(path: str | Path, *, manifest_hash: str | None = None) -> tuple[Surrogate, dict]:
    """Load a saved surrogate without running pickled code (torch.load weights_only=True).

    Args:
        path: a model folder (with surrogate.pt) or the .pt file.
        manifest_hash: when given, the model must have been trained on that dataset.
    Returns:
        (the Surrogate in eval mode, its metadata dict).
    Raises:
        ModelFileError: not a surrogate file, another checkpoint format, or another dataset.
    """
    path = Path(path)
    file = path / "surrogate.pt" if path.is_dir() else path
    if not file.exists():
        raise ModelFileError(f"{file}: no such model file; train one with `python train.py +experiment=tpu95a`")
    try:
        payload = torch.load(file, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - anything unsafe or corrupt is refused the same way
        raise ModelFileError(f"{file}: not a loadable surrogate ({type(err).__name__}: {err})") from None
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        got = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise ModelFileError(f"{file}: checkpoint format {got!r}, expected {CHECKPOINT_FORMAT!r}; retrain the model")
    if payload.get("inputs") != list(INPUTS) or payload.get("scalars") != list(SCALARS):
        raise ModelFileError(
            f"{file}: inputs {payload.get('inputs')} / outputs {payload.get('scalars')} differ from this version's"
        )
    if manifest_hash is not None and payload.get("manifest_hash") != manifest_hash:
        raise ModelFileError(f"{file}: trained on dataset {payload.get('manifest_hash')}, expected {manifest_hash}")
    net = Surrogate(**payload["config"])
    net.load_state_dict(payload["state_dict"])
    net.eval()
    return net, _metadata(file, json.loads(payload["meta"]))


def _metadata(file: Path, trusted: dict) -> dict:
    """The model's metadata: the file's own (trusted) part, with the rest of metadata.json beside
    it (metrics, run ids) when that agrees with it; ModelFileError when it does not."""
    meta_file = file.parent / "metadata.json"
    if not meta_file.exists():
        return dict(trusted)
    written = read_json(meta_file, ModelFileError, "readable JSON", "delete it (the model file has its own)")
    # Compared as JSON, as the file stores them (tuples become lists, keys strings).
    differ = [k for k in trusted if json.loads(json.dumps(written.get(k), default=str)) != trusted[k]]
    if differ:
        raise ModelFileError(
            f"{meta_file}: {', '.join(differ)} disagree with the model file {file.name}; it was edited or belongs "
            "to another model: delete it or retrain"
        )
    return written | trusted


def trained_physics(meta: dict) -> str:
    """The physics hash of the data a model trained on: the second half of its metadata's
    data.manifest_hash (plan hash, then physics hash: `training_record.manifest_hash`); "" where it has none."""
    return str(meta["data"].get("manifest_hash", "")).rpartition("-")[2]


def predict_frame(net: Surrogate, frame: pd.DataFrame) -> pd.DataFrame:
    """The surrogate on a table of inputs (columns INPUTS): scalars with their std and the flank
    as flank_x_00..63, flank_y_00..63 (mm). The form MLflow serves."""
    x = torch.tensor(frame[list(INPUTS)].to_numpy(float), dtype=torch.float32)
    with torch.no_grad():
        p = net(x)
    out = {
        k: getattr(p, k).numpy().astype(float)
        for k in (
            "quality",
            "quality_std",
            "feasible",
            "feasible_std",
            "max_stress",
            "max_stress_std",
            "contact_force",
            "contact_force_std",
            "capacity",
            "capacity_std",
        )
    }
    flank = p.flank.numpy().astype(float)
    for i in range(flank.shape[1]):
        out[f"flank_x_{i:02d}"] = flank[:, i, 0]
    for i in range(flank.shape[1]):
        out[f"flank_y_{i:02d}"] = flank[:, i, 1]
    return pd.DataFrame(out)

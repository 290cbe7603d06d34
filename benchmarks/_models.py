"""Models the benchmarks train into folders of their own, kept from one run of a benchmark to the next."""

from __future__ import annotations

import json
from pathlib import Path

from surrogate.jobs import path_of
from surrogate.training import run as train
from surrogate.training_record import manifest_hash, same_fit


def kept_or_trained(cfg: dict, cases: int | None = None) -> Path:
    """The model folder of `cfg` (paths.models), trained by `train` unless the model already there
    was trained on cfg's dataset (`cases` of its cases when given) with the same model and recipe
    (`same_fit`)."""
    folder, dataset = Path(path_of(cfg, "models")), Path(path_of(cfg, "dataset"))
    meta = folder / "metadata.json"
    if meta.exists() and (dataset / "manifest.json").exists():
        data = json.loads(meta.read_text())["data"]
        same_cases = data.get("manifest_hash") == manifest_hash(dataset) and (
            cases is None or data.get("n_cases") == cases
        )
        if same_cases and same_fit(cfg):
            return folder
        which = "" if cases is None else f"the first {cases} "
        why = f"other cases than {which}of {dataset}" if not same_cases else "another model or recipe"
        print(f"{folder}: trained on {why}; training it again")
    train(cfg)
    return folder

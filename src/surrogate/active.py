"""Active learning: spend the FE where the design decision is made.

    python -m surrogate.active +experiment=tpu95a_active [active.budget=2000 ...]

Round 0 runs a Sobol plan; each later round trains the ensemble on every case so far, asks the
acquisition (`surrogate.acquisition`) for a batch of (design, object) cases, and runs their FE,
until the budget of FE cases; then the final model trains as `train` says. Each round is an
ordinary dataset folder (`round_RR`, resumable chunk by chunk) under `paths.dataset`, whose own
manifest lists the finished rounds and the acquisition, so `load_dataset` reads the whole as one
dataset with a `round` column. A killed job resumes: finished rounds stand, the round in progress
resumes its chunks, and a round's cases come from the model of the round before, which is kept
(and deterministic if it must be retrained). MLflow: one parent run, a nested run per round.
"""

from __future__ import annotations

import json
import logging
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ._checks import whole_number
from ._files import atomic_write_text
from ._version import __version__
from .acquisition import CASE_COLUMNS, Acquisition, propose
from .data import load_dataset, read_manifest
from .generate import generate
from .generate_settings import Settings, config_hash, physics_from_config
from .jobs import hydra_entry, path_of
from .model_files import trained_physics
from .tracking import experiment_id, process_tags
from .training import run as train
from .training_data import object_cells, split
from .training_record import same_fit

__all__ = ["ActiveSettings", "active", "kept_metrics", "main"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ActiveSettings:
    """The `active` config group, checked (see surrogate/conf/active/default.yaml)."""

    seed_cases: int
    batch: int
    budget: int
    seed: int
    round_train: dict
    acquisition: Acquisition

    @classmethod
    def from_config(cls, c: dict) -> ActiveSettings:
        for key in ("seed_cases", "batch", "budget"):
            if not (whole_number(c.get(key)) and c[key] >= 1):
                raise ValueError(f"active.{key} = {c.get(key)!r}: must be an integer >= 1")
        if c["budget"] < c["seed_cases"]:
            raise ValueError(f"active.budget = {c['budget']}: must be at least active.seed_cases = {c['seed_cases']}")
        if not whole_number(c.get("seed")):
            raise ValueError(f"active.seed = {c.get('seed')!r}: must be an integer")
        acq = Acquisition.from_config(dict(c.get("acquisition") or {}))
        return cls(int(c["seed_cases"]), int(c["batch"]), int(c["budget"]), int(c["seed"]), dict(c["round_train"]), acq)

    def sizes(self) -> list[int]:
        """The FE cases of each round: the seed, then batches, the last cut to the budget."""
        sizes, total = [self.seed_cases], self.seed_cases
        while total < self.budget:
            sizes.append(min(self.batch, self.budget - total))
            total += sizes[-1]
        return sizes


def _merge(base: dict, delta: dict) -> dict:
    """base with delta's keys replaced, nested dicts merged key by key."""
    out = dict(base)
    for k, v in delta.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _round_config(cfg: dict, folder: Path, r: int, cases: list[dict] | None) -> dict:
    """The generate config of round r: a Sobol plan of seed_cases for round 0, else the given cases."""
    gen = dict(cfg["generate"])
    if cases is None:
        gen["n_cases"] = cfg["active"]["seed_cases"]
    else:
        gen |= {"plan": "cases", "cases": cases, "n_cases": len(cases)}
    return cfg | {"generate": gen, "paths": dict(cfg["paths"]) | {"dataset": str(folder / f"round_{r:02d}")}}


def _write_manifest(cfg: dict, folder: Path, rounds: list[dict], finished: bool) -> None:
    """The active dataset's manifest: its finished rounds (folder, cases, rows, why each case was
    asked for), the acquisition, the physics, and whether the budget is spent."""
    _, _, _, physics_hash = physics_from_config(cfg)
    plan = {"rounds": [r["plan_hash"] for r in rounds], "active": cfg["active"]}
    manifest = {
        "kind": "active",
        "package_version": __version__,
        "physics_hash": physics_hash,
        "plan_hash": Settings.from_config(cfg["generate"]).plan_hash()[:8] + "-" + config_hash(plan),
        "acquisition": cfg["active"],
        "rounds": rounds,
        "n_cases": sum(r["n_cases"] for r in rounds),
        "n_rows": sum(r["n_rows"] for r in rounds),
        "complete": True,  # every round listed is; `finished`: the budget is spent too
        "finished": finished,
    }
    atomic_write_text(folder / "manifest.json", json.dumps(manifest, indent=2))


def _finished_rounds(cfg: dict, folder: Path) -> list[dict]:
    """The rounds already in `folder`, refused when they were made with other active settings or
    other physics (a resumed job must go on with the plan it started)."""
    if not (folder / "manifest.json").exists():
        return []
    old = read_manifest(folder)
    if not isinstance(old.get("rounds"), list):
        raise ValueError(f"paths.dataset = {str(folder)!r} holds a dataset that is no active-learning one")
    _, _, _, physics_hash = physics_from_config(cfg)
    if old.get("acquisition") != cfg["active"] or old.get("physics_hash") != physics_hash:
        what = "physics" if old.get("physics_hash") != physics_hash else "active settings"
        raise ValueError(
            f"paths.dataset = {str(folder)!r} holds rounds made with other {what}; "
            "run with those settings to resume, or give another paths.dataset"
        )
    return old["rounds"]


def _train_round(cfg: dict, s: ActiveSettings, r: int, n_cases: int, parent: str, final: bool) -> tuple[dict, Path]:
    """Train on rounds 0..r (their first n_cases cases): with `round_train` into models/NAME/rounds/
    round_RR, or as `train` says into models/NAME for the final model. A model already there that
    trained on as many cases with the same settings (`same_fit`) is kept: a resumed job reads it."""
    tags = {"mlflow.parentRunId": parent, "active_round": str(r), "fe_cases": str(n_cases)}
    ml = dict(cfg["mlflow"]) | {"tags": tags}
    data = dict(cfg["data"]) | {"max_cases": n_cases}  # case ids count on across the rounds
    if final:
        round_cfg = cfg | {"mlflow": ml, "data": data}
    else:
        sub = f"rounds/round_{r:02d}"
        paths = dict(cfg["paths"]) | {k: str(Path(cfg["paths"][k]) / sub) for k in ("models", "reports", "checkpoints")}
        round_cfg = cfg | {"train": _merge(cfg["train"], s.round_train), "data": data, "paths": paths}
        round_cfg["mlflow"] = ml | {"registered_model": None}
    model = path_of(round_cfg, "models")
    kept = kept_metrics(round_cfg, n_cases)
    if kept is not None:
        log.info("round %d: the model in %s trained on these %d cases already; kept", r, model, n_cases)
        return kept, model
    return train(round_cfg), model


def kept_metrics(cfg: dict, n_cases: int) -> dict | None:
    """The metrics of the model in cfg's paths.models when it is the one cfg would train on the
    first n_cases cases: that many cases, of this FE's physics (the physics half of its data's
    manifest hash: after an FE revision the rounds are made again, under the same plans), and the
    same fit (`same_fit`); else None, saying why where a model is there."""
    meta_file = path_of(cfg, "models") / "metadata.json"
    if not meta_file.exists():
        return None
    kept = json.loads(meta_file.read_text())
    physics = trained_physics(kept)
    if kept["data"].get("n_cases") != n_cases or physics != physics_from_config(cfg)[3]:
        why = f"{kept['data'].get('n_cases')} cases of physics {physics}"
    elif not same_fit(cfg):
        why = "other settings"
    else:
        return kept["metrics"]
    log.info("the model in %s trained on %s; training it again", meta_file.parent, why)
    return None


def _propose(cfg: dict, s: ActiveSettings, folder: Path, model: Path, r: int, n: int) -> list[dict]:
    """Round r's cases, from the model of round r - 1, as generate's plan cases take them."""
    from .model_files import load_model

    net, meta = load_model(model)
    net.eval()
    df = load_dataset(folder)
    existing = df.drop_duplicates("case_id")[list(CASE_COLUMNS)].to_numpy(float)
    box = {"object": cfg["generate"]["object"], "design": cfg["generate"]["design"]}
    train_cells = set(object_cells(df, cfg["data"], box)[split(df, cfg["data"], box)["train"]].tolist())

    def trainable(objects: np.ndarray) -> np.ndarray:  # objects (n, 3): a1, a2, e2 in a training cell
        frame = pd.DataFrame(objects, columns=["a1", "a2", "e2"]).assign(object="")
        return np.isin(object_cells(frame, cfg["data"], box), list(train_cells))

    cases = propose(net, meta, n, existing, s.seed * 1000 + r, s.acquisition, trainable=trainable)
    log.info("round %d asks for %d cases: %s", r, len(cases), cases["source"].value_counts().to_dict())
    return [
        {k: (None if isinstance(v, float) and np.isnan(v) else v) for k, v in c.items()}
        for c in cases.to_dict("records")
    ]


def active(cfg: dict) -> dict:
    """Run (or resume) the job; returns the final model's metrics."""
    from mlflow import MlflowClient

    s = ActiveSettings.from_config(cfg["active"])
    folder = path_of(cfg, "dataset")
    folder.mkdir(parents=True, exist_ok=True)
    done = _finished_rounds(cfg, folder)
    ml = cfg["mlflow"]
    client = MlflowClient(ml["tracking_uri"])
    experiment = experiment_id(client, ml["tracking_uri"], ml["experiment"])
    tags = {"role": "active", "dataset": str(folder)} | process_tags()
    parent = client.create_run(experiment, run_name=f"{cfg['name']} active", tags=tags).info.run_id
    params = {"budget": s.budget, "batch": s.batch, "seed_cases": s.seed_cases} | asdict(s.acquisition)
    for key, value in params.items():
        client.log_param(parent, key, value)
    try:
        results = _rounds(cfg, s, folder, done, lambda key, v, r: client.log_metric(parent, key, v, step=r), parent)
    except BaseException as err:
        client.set_terminated(parent, status="KILLED" if isinstance(err, KeyboardInterrupt) else "FAILED")
        raise
    client.set_terminated(parent, status="FINISHED")
    return results


def _rounds(cfg: dict, s: ActiveSettings, folder: Path, done: list[dict], log_metric, parent: str) -> dict:
    """Every round in turn, from the first not finished; log_metric(key, value, round) to the parent run."""
    sizes, model, results = s.sizes(), None, {}
    for r, n in enumerate(sizes):
        final = r == len(sizes) - 1
        if r >= len(done):
            cases = None if r == 0 else _propose(cfg, s, folder, model, r, n)
            summary = generate(_round_config(cfg, folder, r, cases), progress=bool(cfg["train"].get("progress")))
            sources = {"sobol": n} if cases is None else dict(Counter(c["source"] for c in cases))
            plan_hash = read_manifest(summary.out)["plan_hash"]
            entry = {"round": r, "folder": summary.out.name, "n_cases": n, "n_rows": summary.n_rows, "sources": sources}
            done = done + [entry | {"plan_hash": plan_hash}]
            _write_manifest(cfg, folder, done, finished=final)
        spent = sum(e["n_cases"] for e in done[: r + 1])
        results, model = _train_round(cfg, s, r, spent, parent, final=False)
        if final:
            results, _ = _train_round(cfg, s, r, spent, parent, final=True)
        log_metric("fe_cases", spent, r)
        for key in ("test/flank_rmse_rel", "test/capacity_rmse_rel", "test/feasible_acc", "fit/best_val_loss"):
            if key in results:
                log_metric(key.replace("/", "_"), results[key], r)
        test = {k: round(v, 4) for k, v in results.items() if k.startswith("test/")}
        log.info("round %d: %d FE cases so far; %s", r, spent, test)
    return results


def main() -> None:
    """Hydra entry point: `python -m surrogate.active +experiment=NAME [overrides]`."""
    hydra_entry(active, "surrogate.active")


if __name__ == "__main__":
    main()

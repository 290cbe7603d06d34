"""Active learning: the acquisition's batches, plan cases, the rounds dataset, and a job that resumes exactly."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from conftest import ROOT, compose_config

from surrogate.acquisition import CASE_COLUMNS, Acquisition, propose
from surrogate.active import ActiveSettings
from surrogate.data import DatasetError, load_dataset
from surrogate.generate import Settings, generate, plan_samples
from surrogate.model_files import load_model


@pytest.fixture(scope="module")
def model(trained):
    _, _, tmp = trained
    net, meta = load_model(tmp / "models")
    return net.eval(), meta


def _box(meta):
    r = meta["input_ranges"]
    lo = np.array([r["design"]["a"][0], r["design"]["h"][0], *(r["object"][k][0] for k in ("a1", "a2", "e2"))])
    hi = np.array([r["design"]["a"][1], r["design"]["h"][1], *(r["object"][k][1] for k in ("a1", "a2", "e2"))])
    return lo, hi


@pytest.mark.slow  # trains the small model (the session's `trained`)
def test_a_batch_lies_in_the_box_with_its_shares_and_no_near_duplicates(model):
    net, meta = model
    lo, hi = _box(meta)
    existing = lo + np.random.default_rng(0).random((40, 5)) * (hi - lo)
    acq = Acquisition(decision=0.5, edge=0.25, min_distance=0.05)
    batch = propose(net, meta, 24, existing, seed=3, acq=acq)
    x = batch[list(CASE_COLUMNS)].to_numpy(float)
    assert len(batch) == 24 and ((x >= lo - 1e-9) & (x <= hi + 1e-9)).all() and (x[:, 0] < x[:, 1]).all()
    assert batch["source"].value_counts().to_dict() == {"decision": 12, "edge": 6, "explore": 6}
    assert ((batch["shift"] >= 0) & (batch["shift"] < 1)).all()
    unit = (x - lo) / (hi - lo)
    pairwise = np.linalg.norm(unit[:, None] - unit[None], axis=2)[np.triu_indices(len(x), 1)]
    to_existing = np.linalg.norm(unit[:, None] - ((existing - lo) / (hi - lo))[None], axis=2)
    assert pairwise.min() >= 0.05 and to_existing.min() >= 0.05
    again = propose(net, meta, 24, existing, seed=3, acq=acq)
    assert again.equals(batch)  # deterministic in its seed
    assert not propose(net, meta, 24, existing, seed=4, acq=acq).equals(batch)


@pytest.mark.slow  # trains the small model (the session's `trained`)
def test_decision_cases_are_the_searchs_own_optimum_of_their_task_and_held_out_objects_are_left(model):
    import torch

    from surrogate.objective import _objective
    from surrogate.objects import Superquadric

    net, meta = model
    lo, hi = _box(meta)
    acq = Acquisition(decision=1.0, edge=0.0, jitter=0.0, min_distance=0.0, grid=9)
    batch = propose(net, meta, 6, np.empty((0, 5)), seed=1, acq=acq)
    a, h = np.meshgrid(np.linspace(lo[0], hi[0], 9), np.linspace(lo[1], hi[1], 9), indexing="ij")
    ta, th = torch.tensor(a.ravel(), dtype=torch.float32), torch.tensor(h.ravel(), dtype=torch.float32)
    cell = ((hi[0] - lo[0]) / 8, (hi[1] - lo[1]) / 8)
    for row in batch.itertuples():
        obj = [("o", Superquadric(row.a1, row.a2, row.e2))]
        objective = _objective(net, ta, th, obj, [row.task_F], 1.0, 0.9, "min")["objective"]
        best = int(objective.argmax())
        # the grid's best, climbed by the search's local screens: no worse, and within a cell of it
        mine = _objective(net, torch.tensor([row.a]), torch.tensor([row.h]), obj, [row.task_F], 1.0, 0.9, "min")
        # (float32 noise: the grid is scored as one batch of 81, the choice alone)
        assert float(mine["objective"][0]) >= float(objective[best]) - 1e-6 * (1 + abs(float(objective[best])))
        assert abs(row.a - a.ravel()[best]) <= cell[0] + 1e-6 and abs(row.h - h.ravel()[best]) <= cell[1] + 1e-6
    grid_only = propose(net, meta, 6, np.empty((0, 5)), seed=1, acq=replace(acq, refine_steps=0))
    for row in grid_only.itertuples():
        obj = [("o", Superquadric(row.a1, row.a2, row.e2))]
        best = int(_objective(net, ta, th, obj, [row.task_F], 1.0, 0.9, "min")["objective"].argmax())
        assert (row.a, row.h) == pytest.approx((a.ravel()[best], h.ravel()[best]))
    assert batch["source"].eq("decision").all() and batch["task_F"].between(*meta["input_ranges"]["force"]).all()
    small = lambda objects: objects[:, 0] < 30.0  # noqa: E731 - objects with a1 under 30 mm only
    kept = propose(net, meta, 8, np.empty((0, 5)), seed=2, acq=Acquisition(), trainable=small)
    assert len(kept) == 8 and (kept["a1"] < 30.0).all()


@pytest.mark.parametrize(
    "group, word",
    [
        ({"decision": 1.5}, "active.acquisition.decision = 1.5"),
        ({"decision": 0.7, "edge": 0.5}, r"decision \+ edge = 1.2"),
        ({"grid": 1}, "active.acquisition.grid = 1"),
        ({"refine_steps": -1}, "active.acquisition.refine_steps = -1"),
        ({"resolution": 0.0}, "active.acquisition.resolution = 0.0"),
    ],
)
def test_a_bad_acquisition_is_refused_naming_the_key(group, word):
    with pytest.raises(ValueError, match=word):
        Acquisition.from_config(group)


@pytest.mark.parametrize(
    "change, word",
    [({"budget": 4}, "active.budget = 4"), ({"batch": 0}, "active.batch = 0"), ({"seed": 0.5}, "active.seed")],
)
def test_bad_active_settings_are_refused(change, word):
    c = compose_config("+experiment=small")["active"] | change
    with pytest.raises(ValueError, match=word):
        ActiveSettings.from_config(c)


def test_the_rounds_fill_the_budget_exactly():
    s = ActiveSettings.from_config(compose_config("+experiment=tpu95a_active")["active"])
    assert s.sizes() == [512, 496, 496, 496] and sum(s.sizes()) == s.budget <= 2000


def test_plan_cases_runs_the_given_cases_and_refuses_one_outside_the_box(tmp_path):
    gen = compose_config("+experiment=small")["generate"]
    cases = [{"a": 0.8, "h": 10.0, "a1": 30.0, "a2": 25.0, "e2": 1.0, "shift": 0.25, "source": "edge"}]
    s = Settings.from_config(gen | {"plan": "cases", "cases": cases})
    rows = plan_samples(s)
    assert len(rows) == gen["forces_per_case"] and (rows[["a", "h", "a1", "a2", "e2"]].nunique() == 1).all()
    lo, hi = gen["force"]
    np.testing.assert_allclose(rows["F"], lo + (hi - lo) * ((0.25 + np.arange(len(rows)) / len(rows)) % 1))
    assert Settings.from_config(gen).plan_hash() != s.plan_hash()
    with pytest.raises(ValueError, match=r"generate.cases\[0\].*must lie in the box \(a1\)"):
        Settings.from_config(gen | {"plan": "cases", "cases": [cases[0] | {"a1": 500.0}]})
    with pytest.raises(ValueError, match="plan cases needs the cases"):
        Settings.from_config(gen | {"plan": "cases"})


def _job(folder, *extra):
    args = [sys.executable, "-m", "surrogate.active", "+experiment=small", "name=act"]
    args += ["active.seed_cases=8", "active.batch=8", "active.budget=24", "generate.chunk_size=2", "generate.n_jobs=1"]
    args += [f"paths.{k}={folder / k}" for k in ("dataset", "models", "reports", "checkpoints")]
    args += [f"mlflow.tracking_uri=sqlite:///{folder / 'mlflow.db'}", "train.progress=false"]
    args += ["train.capacity_cv.folds=0", "trainer.max_epochs=2", *extra]
    return args


def _rows(folder) -> pd.DataFrame:
    df = load_dataset(folder / "dataset")
    df["flank"] = [f.tobytes() for f in df["flank"]]
    return df.drop(columns=["wall_time"]).sort_values("sample_id").reset_index(drop=True)


@pytest.mark.slow
def test_a_job_killed_mid_round_resumes_to_the_rows_of_an_uninterrupted_one(tmp_path):
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    subprocess.run(_job(whole), cwd=ROOT, check=True, capture_output=True)
    proc = subprocess.Popen(_job(killed), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline and len(list((killed / "dataset").glob("round_01/chunk_*.parquet"))) < 2:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)  # mid-round: round 1 has some of its chunks
    proc.wait()
    assert not (killed / "models" / "metadata.json").exists()  # killed before the final model
    subprocess.run(_job(killed), cwd=ROOT, check=True, capture_output=True)
    pd.testing.assert_frame_equal(_rows(whole), _rows(killed))
    manifest = json.loads((killed / "dataset" / "manifest.json").read_text())
    assert [r["n_cases"] for r in manifest["rounds"]] == [8, 8, 8] and manifest["finished"]
    meta = json.loads((killed / "models" / "metadata.json").read_text())
    assert meta["data"]["n_cases"] == 24
    # MLflow: a parent run per job, a nested run per round (and the final one) under it
    from mlflow import MlflowClient

    client = MlflowClient(f"sqlite:///{whole / 'mlflow.db'}")
    experiment = client.get_experiment_by_name(compose_config("+experiment=small")["mlflow"]["experiment"])
    runs = client.search_runs([experiment.experiment_id])
    parents = [r for r in runs if r.data.tags.get("role") == "active"]
    nested = [r for r in runs if r.data.tags.get("mlflow.parentRunId") == parents[0].info.run_id]
    assert len(parents) == 1 and sorted(r.data.tags["fe_cases"] for r in nested) == ["16", "24", "24", "8"]
    assert [m.value for m in client.get_metric_history(parents[0].info.run_id, "fe_cases")] == [8, 16, 24]


def test_a_rounds_dataset_loads_as_one_with_a_round_column(tmp_path):
    folder = tmp_path / "active"
    cfg = compose_config("+experiment=small", "generate.n_cases=4", "generate.chunk_size=2", "generate.n_jobs=1")
    for r in range(2):
        generate(cfg | {"paths": cfg["paths"] | {"dataset": str(folder / f"round_{r:02d}")}}, progress=False)
    rounds = [{"round": r, "folder": f"round_{r:02d}", "n_cases": 4, "n_rows": 16} for r in range(2)]
    (folder / "manifest.json").write_text(json.dumps({"rounds": rounds, "complete": True}))
    df = load_dataset(folder)
    assert df["round"].tolist() == [0] * 16 + [1] * 16
    assert df["case_id"].tolist() == sorted(df["case_id"]) and df["case_id"].nunique() == 8
    assert df["sample_id"].is_unique
    (folder / "manifest.json").write_text(json.dumps({"rounds": rounds[:1] + [rounds[1] | {"n_cases": 5}]}))
    with pytest.raises(DatasetError, match="4 cases, the manifest says 5"):
        load_dataset(folder)


def test_a_job_refuses_to_resume_rounds_of_other_settings(tmp_path):
    from surrogate.active import active

    folder = tmp_path / "data"
    folder.mkdir()
    cfg = compose_config("+experiment=small", f"paths.dataset={folder}")
    theirs = {"rounds": [], "acquisition": cfg["active"] | {"batch": 99}, "physics_hash": "x"}
    (folder / "manifest.json").write_text(json.dumps(theirs))
    with pytest.raises(ValueError, match="holds rounds made with other physics"):
        active(cfg)
    (folder / "manifest.json").write_text(json.dumps({"n_rows": 4, "chunks": {}}))
    with pytest.raises(ValueError, match="no active-learning one"):
        active(cfg)


def test_a_model_is_kept_only_for_the_fit_its_run_had(tmp_path):
    import yaml

    from surrogate.training_record import same_fit

    cfg = compose_config("+experiment=small", f"paths.reports={tmp_path}")
    assert not same_fit(cfg)  # no run there
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))  # as log_run writes it
    assert same_fit(cfg)
    assert same_fit(cfg | {"train": cfg["train"] | {"progress": not cfg["train"].get("progress", True)}})
    assert not same_fit(cfg | {"train": cfg["train"] | {"steps": cfg["train"]["steps"] + 1}})
    assert not same_fit(cfg | {"data": cfg["data"] | {"max_cases": 3}})
    assert not same_fit(cfg | {"model": cfg["model"] | {"members": 99}})


def test_a_round_model_is_kept_only_for_this_fe_s_physics_and_its_cases(tmp_path):
    """After an FE revision the rounds are made again under the same plans: a model of the old
    data trained on as many cases with the same settings must not be kept."""
    import yaml

    from surrogate.active import kept_metrics
    from surrogate.generate_settings import physics_from_config

    cfg = compose_config("+experiment=small", f"paths.reports={tmp_path / 'reports'}", f"paths.models={tmp_path / 'm'}")
    assert kept_metrics(cfg, 8) is None  # no model there
    (tmp_path / "reports").mkdir()
    (tmp_path / "reports" / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))  # as log_run writes it
    (tmp_path / "m").mkdir()
    now = physics_from_config(cfg)[3]

    def model(n_cases: int, physics: str) -> None:
        data = {"n_cases": n_cases, "manifest_hash": f"0123abcd-{physics}"}
        (tmp_path / "m" / "metadata.json").write_text(json.dumps({"data": data, "metrics": {"test/n": 5}}))

    model(8, now)
    assert kept_metrics(cfg, 8) == {"test/n": 5}
    assert kept_metrics(cfg, 9) is None
    model(8, "0" * 16)  # another FE revision's data
    assert kept_metrics(cfg, 8) is None

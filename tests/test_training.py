"""Training for real on small data: the run's outputs, MLflow, safe reloading, splits, models."""

import json
import logging
import os
import pickle
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import lightning as L
import mlflow
import numpy as np
import pandas as pd
import pytest
import torch
from conftest import ROOT, compose_config
from torch.utils.data import DataLoader, TensorDataset

from surrogate.calibration import fit_capacity_heads
from surrogate.data import load_dataset
from surrogate.fit_numerics import denormals_flushed
from surrogate.model import INPUTS, Surrogate
from surrogate.model_files import ModelFileError, load_model, save_model
from surrogate.module import SurrogateModule
from surrogate.progress import FitProgress
from surrogate.simulate import FE_REVISION
from surrogate.targets import TrainingData
from surrogate.training import (
    batch_loader,
    metrics,
    predict_surrogate,
    split,
    to_tensors,
    training_epochs,
    unseen_object_rows,
)

pytestmark = pytest.mark.slow  # trains models


def test_run_writes_metrics_model_and_reports(trained):
    cfg, results, tmp = trained
    on_disk = json.loads((tmp / "reports" / "metrics.json").read_text())
    assert on_disk == results | {"fe_revision": FE_REVISION}  # the FE the rows came from, for the pages
    for prefix in ("test", "knn", "gp"):
        for key in ("flank_rmse_mm", "flank_rmse_rel", "quality_mae", "feasible_acc", "feasible_brier"):
            assert np.isfinite(results[f"{prefix}/{key}"])
    assert 0.05 < results["capacity_scale"] < 20 and np.isfinite(results["test/capacity_rmse_rel"])
    # The spreads are scaled out of fold over the training object cells (train.capacity_cv), not
    # on the validation objects (here too few of their capacities are exact: the scale stays 1).
    assert results["capacity_scale"] != results["capacity_scale_val"]
    assert all(0.05 < v < 20 for k, v in results.items() if k.startswith("capacity_scale_fold"))
    assert (tmp / "models" / "surrogate.pt").exists()
    meta = json.loads((tmp / "models" / "metadata.json").read_text())
    assert meta["data"]["manifest_hash"] and meta["input_ranges"]["design"]["a"] == [0.4, 1.6]
    assert (tmp / "reports" / "parity.png").read_bytes()[:4] == b"\x89PNG"


def test_mlflow_run_has_params_metrics_artifacts_and_registered_model(trained):
    cfg, results, tmp = trained
    client = mlflow.MlflowClient(tracking_uri=cfg["mlflow"]["tracking_uri"])
    exp = client.get_experiment_by_name(cfg["mlflow"]["experiment"])
    assert exp.tags["mlflow.experimentKind"] == "custom_model_development"  # the UI's model-training view
    runs = {
        run.data.tags["role"] + run.data.tags.get("baseline", ""): run
        for run in client.search_runs([exp.experiment_id])
    }
    assert set(runs) == {"surrogate", "baselineknn", "baselinegp"}
    r = runs["surrogate"]
    assert r.data.params["model.kind"] == "mlp" and r.data.params["name"] == "small"
    assert not [k for k in r.data.params if "/" in k]  # each key once, as the flattened config has it
    assert "train/loss" in r.data.metrics and "val/loss" in r.data.metrics
    assert r.data.metrics["test/flank_rmse_mm"] == pytest.approx(results["test/flank_rmse_mm"])
    assert r.data.metrics["fit/best_epoch"] == 0 and "fit/best_val_loss" in r.data.metrics
    assert not [k for k in r.data.metrics if k.startswith(("knn/", "gp/"))]
    # The baselines are runs of their own, beside it, under the same metric names.
    for kind in ("knn", "gp"):
        b = runs[f"baseline{kind}"]
        assert b.data.tags["surrogate_run"] == r.info.run_id
        assert b.data.metrics["test/flank_rmse_mm"] == pytest.approx(results[f"{kind}/flank_rmse_mm"])
    (used,) = r.inputs.dataset_inputs  # the FE dataset, named by its manifest hash
    meta = json.loads((tmp / "models" / "metadata.json").read_text())
    assert used.dataset.digest == meta["data"]["manifest_hash"][:36] and used.dataset.name == "small"
    artifacts = {a.path for a in client.list_artifacts(r.info.run_id)}
    assert {"metrics.json", "surrogate.pt", "parity.png", "config.yaml"} <= artifacts
    # Beside the run's database, not in the working directory's mlruns/ (orphaned once tmp is gone).
    assert exp.artifact_location == str(tmp / "mlruns" / cfg["mlflow"]["experiment"])
    assert r.info.artifact_uri.startswith(str(tmp))
    versions = client.search_model_versions(f"name='{cfg['mlflow']['registered_model']}'")
    assert versions and versions[0].run_id == r.info.run_id and "small" in versions[0].description
    registered = client.get_registered_model(cfg["mlflow"]["registered_model"])
    assert "champion" in registered.description and not registered.aliases  # a small run moves no alias
    mlflow.set_tracking_uri(cfg["mlflow"]["tracking_uri"])
    served = mlflow.pyfunc.load_model(f"models:/{cfg['mlflow']['registered_model']}/latest")
    x = pd.DataFrame([[0.8, 10.0, 3.0, 37.5, 37.5, 1.0]], columns=list(INPUTS))
    out = served.predict(x)
    net, _ = load_model(tmp / "models")
    with torch.no_grad():
        direct = net(torch.tensor(x.to_numpy(), dtype=torch.float32))
    assert out["quality"].iloc[0] == pytest.approx(float(direct.quality[0]), abs=1e-6)
    # Its requirements are the packages it imports, pinned as installed (torch among them, without its +cpu).
    uri = f"models:/{cfg['mlflow']['registered_model']}/latest/requirements.txt"
    pinned = dict(line.split("==") for line in Path(mlflow.artifacts.download_artifacts(uri)).read_text().split())
    assert set(pinned) == {"mlflow", "numpy", "pandas", "scipy", "torch", "surrogate"}
    assert pinned["torch"] == torch.__version__.split("+")[0] and pinned["numpy"] == np.__version__


def test_a_served_import_not_installed_is_left_out_of_the_requirements_with_a_warning(monkeypatch, caplog):
    from surrogate import tracking

    monkeypatch.setattr(tracking, "SERVED_IMPORTS", ("numpy", "no-such-package-here"))
    with caplog.at_level(logging.WARNING, logger="surrogate.tracking"):
        assert tracking.served_requirements() == [f"numpy=={np.__version__}"]
    assert "no-such-package-here is not installed" in caplog.text


def test_reloading_reproduces_the_reported_test_metrics_exactly(trained, small_dataset):
    cfg, results, tmp = trained
    net, meta = load_model(tmp / "models")
    df = load_dataset(small_dataset)
    tensors = to_tensors(df, cfg["geometry"]["L"])
    parts = split(df, cfg["data"], {"object": cfg["generate"]["object"], "design": cfg["generate"]["design"]})
    test = tensors.subset(parts["test"])
    again = metrics(predict_surrogate(net, test.x), test, cfg["geometry"]["L"])
    assert again["flank_rmse_mm"] == results["test/flank_rmse_mm"]
    assert again["quality_mae"] == results["test/quality_mae"]


def _net() -> Surrogate:
    torch.manual_seed(0)
    net = Surrogate(kind="mlp", width=16, depth=2, ensemble=3)
    net.x_mean.copy_(torch.tensor([1.0, 10.0, 2.5, 30.0, 30.0, 0.8]))
    return net.eval()


def test_save_then_load_is_exact_and_weights_only(tmp_path):
    net = _net()
    save_model(net, tmp_path, {"data": {"manifest_hash": "abc"}})
    payload = torch.load(tmp_path / "surrogate.pt", weights_only=True)  # no pickled objects inside
    assert payload["format"].startswith("finray-surrogate")
    loaded, _ = load_model(tmp_path, manifest_hash="abc")
    x = torch.tensor([[0.8, 10.0, 3.0, 37.5, 37.5, 1.0], [1.2, 6.0, 1.0, 20.0, 40.0, 0.3]])
    with torch.no_grad():
        a, b = net(x), loaded(x)
    assert (
        torch.equal(a.flank, b.flank)
        and torch.equal(a.quality, b.quality)
        and torch.equal(a.feasible_std, b.feasible_std)
    )


class _Exploit:
    def __reduce__(self):
        return (print, ("pickled code ran",))


def test_a_file_with_pickled_code_is_refused(tmp_path, capsys):
    bad = tmp_path / "surrogate.pt"
    with open(bad, "wb") as f:
        pickle.dump({"format": "finray-surrogate/1", "payload": _Exploit()}, f)
    with pytest.raises(ModelFileError, match="not a loadable surrogate"):
        load_model(bad)
    assert "pickled code ran" not in capsys.readouterr().out


def test_other_format_or_dataset_gives_a_clear_error(tmp_path):
    net = _net()
    save_model(net, tmp_path, {"data": {"manifest_hash": "abc"}})
    with pytest.raises(ModelFileError, match="trained on dataset abc, expected xyz"):
        load_model(tmp_path, manifest_hash="xyz")
    payload = torch.load(tmp_path / "surrogate.pt", weights_only=True)
    torch.save(payload | {"format": "finray-surrogate/0"}, tmp_path / "old.pt")
    with pytest.raises(ModelFileError, match="checkpoint format 'finray-surrogate/0'"):
        load_model(tmp_path / "old.pt")
    torch.save(payload | {"inputs": ["a", "h"]}, tmp_path / "other.pt")
    with pytest.raises(ModelFileError, match="inputs"):
        load_model(tmp_path / "other.pt")
    with pytest.raises(ModelFileError, match="no such model file"):
        load_model(tmp_path / "missing")


def test_split_keeps_test_objects_and_held_out_designs_out_of_training(small_dataset):
    cfg = compose_config("+experiment=small")
    df = load_dataset(small_dataset)
    parts = split(
        df,
        cfg["data"] | {"object_bins": [2, 2, 2]},
        {"object": cfg["generate"]["object"], "design": cfg["generate"]["design"]},
    )
    assert len(set(parts["train"]) & set(parts["test"])) == 0 and len(set(parts["train"]) & set(parts["val"])) == 0
    box = cfg["generate"]["object"]

    def cell(i):
        r = df.iloc[i]
        return tuple(min(int((r[k] - box[k][0]) / (box[k][1] - box[k][0]) * 2), 1) for k in ("a1", "a2", "e2"))

    train_cells = {cell(i) for i in parts["train"]}
    test_only = set(parts["test"]) - set(parts["test_designs"])
    assert all(cell(i) not in train_cells for i in test_only)
    assert list(unseen_object_rows(parts)) == sorted(test_only)
    # the rows of one case (one trace, several forces) never straddle splits
    where = {i: k for k in ("train", "val", "test") for i in parts[k]}
    held = set(parts["test_designs"])
    for _, rows in df.groupby("case_id").groups.items():
        assert len({where.get(i, "held") for i in rows}) == 1 and len({i in held for i in rows}) == 1


@pytest.mark.parametrize("kind", ["mlp", "neural_field"])
def test_both_heads_learn_on_small_data(small_dataset, kind):
    cfg = compose_config("+experiment=small", f"model={kind}", "model.width=64", "model.ensemble=2")
    df = load_dataset(small_dataset)
    tensors = to_tensors(df, cfg["geometry"]["L"])
    model = dict(cfg["model"]) | {"n_stations": 64, "finger_length": cfg["geometry"]["L"]}
    module = SurrogateModule(model, {"lr": 3e-3, "weight_decay": 0.0}, dict(cfg["train"]["loss_weights"]))
    module.net.fit_scalers(*tensors)
    loader = DataLoader(
        TensorDataset(*tensors), batch_size=32, shuffle=True, generator=torch.Generator().manual_seed(0)
    )

    def capacity_loss() -> float:  # the censored likelihood the capacity heads learn by
        with torch.no_grad():
            per = module.net.capacity_nll(module.net.capacity_normalised(tensors.x), tensors.capacity)
        m = tensors.not_failed
        return float(((per * m).sum(1) / m.sum()).mean())

    with torch.no_grad():
        before = float(module.losses(tensors)["total"])
    capacity_before = capacity_loss()
    L.seed_everything(0)
    trainer = L.Trainer(
        max_epochs=40,
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
        deterministic=True,
    )
    trainer.fit(module, loader, DataLoader(TensorDataset(*tensors), batch_size=64))
    # then the capacity heads alone, as training trains them after the fit
    fit_capacity_heads(module.net, tensors, epochs=40, batch_size=32, optim={"lr": 3e-3, "weight_decay": 0.0}, seed=0)
    module.eval()
    with torch.no_grad():
        after = float(module.losses(tensors)["total"])
    assert after < 0.3 * before and capacity_loss() < 0.3 * capacity_before
    pred = module.net(tensors.x[:4])
    assert pred.flank.shape == (4, 64, 2) and pred.quality_std.shape == (4,) and torch.all(pred.feasible <= 1)
    # The capacity does not depend on the target force, so feasibility can only fall as F rises.
    forces = torch.tensor([0.5, 1.0, 2.0, 4.0, 8.0])
    x = torch.tensor([[0.8, 10.0, 0.0, 30.0, 30.0, 1.0]]).repeat(len(forces), 1)
    x[:, 2] = forces
    with torch.no_grad():
        p = module.net(x)
    assert torch.allclose(p.capacity, p.capacity[0].expand(len(forces)))
    assert torch.all(p.feasible[1:] <= p.feasible[:-1])
    # The design search's fused pass over both heads gives what the heads give one by one.
    with torch.no_grad():
        scalars, (mean, spread) = module.net.search_heads(tensors.x[:16])
        one_mean, one_spread = module.net.log_capacity(tensors.x[:16])
        assert torch.allclose(scalars, module.net.quality_head(tensors.x[:16]), atol=1e-5)
        assert torch.allclose(mean, one_mean, atol=1e-5) and torch.allclose(spread, one_spread, atol=1e-5)
        # The evaluation pass (all members stacked, for the MLP) is the members' own, one by one.
        net = module.net.eval()
        z = (tensors.x[:16] - net.x_mean) / net.x_std
        for stacked, own in zip(
            net.normalised(tensors.x[:16]), (torch.stack([m(z)[i] for m in net.members]) for i in range(3))
        ):
            assert torch.allclose(stacked, own, atol=1e-5)
        # ... and in bfloat16, for screening, the same to bfloat16's 3 digits, in float32
        fast, (fast_mean, _) = module.net.search_heads(tensors.x[:16], torch.bfloat16)
        assert fast.dtype == torch.float32 and fast_mean.dtype == torch.float32
        assert torch.allclose(fast[..., 0], scalars[..., 0], atol=0.03) and torch.allclose(fast_mean, mean, atol=0.03)


def test_denormals_are_flushed_to_zero_inside_the_block_only():
    tiny = torch.tensor(1e-40, dtype=torch.float32)  # below float32's smallest normal, 1.2e-38
    assert float(tiny * 1.0) == pytest.approx(1e-40, rel=1e-3)
    with denormals_flushed():
        assert float(tiny * 1.0) == 0.0
        with denormals_flushed():
            pass
        assert float(tiny * 1.0) == 0.0  # a nested block leaves it on
    assert float(tiny * 1.0) == pytest.approx(1e-40, rel=1e-3)
    with pytest.raises(RuntimeError, match="inside"):
        with denormals_flushed():
            raise RuntimeError("inside")
    assert float(tiny * 1.0) == pytest.approx(1e-40, rel=1e-3)


def test_the_epochs_follow_the_data_unless_fixed():
    cfg = {"trainer": {"max_epochs": None}, "train": {"steps": 2000}, "data": {"batch_size": 256}}
    assert training_epochs(cfg, 11000) == 47  # 43 batches an epoch
    assert training_epochs(cfg, 5500) == 91  # half the rows, twice the epochs: the same steps
    assert training_epochs(cfg | {"trainer": {"max_epochs": 3}}, 11000) == 3
    budgets = cfg | {"train": {"steps": 2000, "capacity_steps": 4000}}  # the capacity heads' own
    assert training_epochs(budgets, 11000) == 47 and training_epochs(budgets, 11000, "capacity_steps") == 94
    with pytest.raises(ValueError, match="train.capacity_steps = 0"):
        training_epochs(cfg | {"train": {"capacity_steps": 0}}, 100, "capacity_steps")
    with pytest.raises(ValueError, match="train.steps = 0"):
        training_epochs(cfg | {"train": {"steps": 0}}, 100)
    with pytest.raises(ValueError, match="trainer.max_epochs = -1"):
        training_epochs(cfg | {"trainer": {"max_epochs": -1}}, 100)


def _tiny_fit(small_dataset, epochs: int, callbacks: list) -> SurrogateModule:
    """A one-member, 16-wide surrogate fitted for a few epochs on the small dataset, with callbacks."""
    cfg = compose_config("+experiment=small", "model.width=16", "model.ensemble=1")
    tensors = to_tensors(load_dataset(small_dataset), cfg["geometry"]["L"])
    model_cfg = dict(cfg["model"]) | {"n_stations": 64, "finger_length": cfg["geometry"]["L"]}
    module = SurrogateModule(model_cfg, cfg["train"]["optim"], cfg["train"]["loss_weights"])
    module.net.fit_scalers(*tensors)
    loader = DataLoader(TensorDataset(*tensors), batch_size=32)
    trainer = L.Trainer(
        max_epochs=epochs,
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
        callbacks=callbacks,
    )
    trainer.fit(module, loader, loader)
    return module


def test_progress_off_a_terminal_is_log_lines_with_the_epoch_and_losses(small_dataset, caplog):
    with caplog.at_level(logging.INFO, logger="surrogate.progress"):
        _tiny_fit(small_dataset, 4, [FitProgress(lines=True, every=2)])
    lines = [r.getMessage() for r in caplog.records if r.name == "surrogate.progress"]
    assert [line.split()[1] for line in lines] == ["2/4", "4/4"]
    assert all("train/loss" in line and "val/loss" in line and "s left" in line for line in lines)


def test_the_logged_epoch_losses_are_the_row_weighted_means_of_the_batches(small_dataset):
    module = _tiny_fit(small_dataset, 1, [])
    tensors = to_tensors(load_dataset(small_dataset), 100.0)
    batches = [tensors.subset(slice(i, i + 32)) for i in range(0, tensors.x.shape[0], 32)]  # the val loader's
    with torch.no_grad():
        per_batch = [(module.losses(b), b.x.shape[0]) for b in batches]
    logged = module.trainer.callback_metrics
    for key in ("total", "flank", "quality"):
        want = sum(float(losses[key]) * rows for losses, rows in per_batch) / tensors.x.shape[0]
        assert float(logged["val/loss" if key == "total" else f"val/loss_{key}"]) == pytest.approx(want, rel=1e-5)
    assert {"train/loss", "train/loss_flank", "train/loss_quality"} <= set(logged)
    assert not [k for k in logged if "capacity" in k]  # its heads are trained apart, after the fit


def test_only_a_run_of_the_experiment_as_configured_moves_the_champion_alias():
    from surrogate.tracking import champion_alias, run_name

    assert champion_alias("champion", ["+experiment=tpu95a"], multirun=False) == "champion"
    assert champion_alias("champion", ["+experiment=tpu95a", "generate.n_jobs=4"], multirun=False) == "champion"
    assert champion_alias("champion", ["+experiment=tpu95a", "model.width=32"], multirun=False) is None
    assert champion_alias("champion", ["+experiment=tpu95a"], multirun=True) is None  # a sweep never
    assert champion_alias("champion", ["model.width=32", "mlflow.alias=champion"], multirun=False) == "champion"
    assert champion_alias(None, ["+experiment=small"], multirun=False) is None
    assert run_name("tpu95a", ["+experiment=tpu95a", "model.width=128", "mlflow.alias=x"]) == "tpu95a model.width=128"


def test_an_edited_or_deleted_metadata_json_cannot_change_what_the_model_rests_on(trained, tmp_path):
    _, _, run_dir = trained
    model = tmp_path / "model"
    shutil.copytree(run_dir / "models", model)
    _, meta = load_model(model)
    written = json.loads((model / "metadata.json").read_text())
    for key, edit in (
        ("input_ranges", lambda m: m["input_ranges"]["design"].update(h=[4.0, 40.0])),
        ("material", lambda m: m["material"].update(E=50.0)),
        ("capacity_ceiling", lambda m: m.update(capacity_ceiling=100.0)),
    ):
        edited = json.loads(json.dumps(written))
        edit(edited)
        (model / "metadata.json").write_text(json.dumps(edited))
        with pytest.raises(ModelFileError, match=f"metadata.json: {key} disagree with the model file"):
            load_model(model)
    (model / "metadata.json").write_text("{ not json")
    with pytest.raises(ModelFileError, match="metadata.json: not readable JSON"):
        load_model(model)
    (model / "metadata.json").unlink()  # the ranges and the physics stay: they are in the model file
    _, alone = load_model(model)
    for key in ("input_ranges", "material", "geometry", "grasp", "capacity_ceiling", "data"):
        assert alone[key] == meta[key]


@pytest.mark.parametrize(
    "override, word",
    [
        ("model.width=0", "model.width = 0"),
        ("model.ensemble=0", "model.ensemble = 0"),
        ("data.batch_size=0", "data.batch_size = 0"),
        ("train.optim.lr=-1", "train.optim.lr = -1"),
        ("trainer.max_epochs=0", "trainer.max_epochs = 0"),
        ("name=../x", "name = '../x'"),
        ("name=a/b", "name = 'a/b'"),
    ],
)
def test_degenerate_or_unsafe_settings_are_refused_before_any_work(override, word):
    from surrogate.training import check_config

    with pytest.raises(ValueError, match=re.escape(word)):
        check_config(compose_config("+experiment=small", override))


def test_train_py_says_a_bad_value_in_one_line(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "train.py",
            "+experiment=small",
            "model.width=0",
            f"mlflow.tracking_uri=sqlite:///{tmp_path}/m.db",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and proc.stderr.strip() == "train.py: error: model.width = 0: must be an integer >= 1"


def test_a_sweeps_jobs_get_folders_of_their_own():
    from surrogate.training import sweep_folders

    cfg = compose_config("+experiment=small")
    a, b = sweep_folders(cfg, "0_model.width=32"), sweep_folders(cfg, "1_model.width=48")
    assert a["paths"]["models"] == "models/small/sweep/0_model.width=32"
    assert a["paths"]["reports"] != b["paths"]["reports"] and cfg["paths"]["models"] == "models/small"


def test_a_run_whose_process_died_is_marked_killed(tmp_path):
    from surrogate.tracking import mark_orphaned_runs, process_tags

    client = mlflow.MlflowClient(tracking_uri=f"sqlite:///{tmp_path / 'm.db'}")
    exp = client.create_experiment("x")
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    gone = client.create_run(exp, tags=process_tags() | {"pid": str(dead.pid)}).info.run_id
    alive = client.create_run(exp, tags=process_tags()).info.run_id  # this process
    assert mark_orphaned_runs(client, exp, current="") == [gone]
    assert client.get_run(gone).info.status == "KILLED" and client.get_run(alive).info.status == "RUNNING"


@pytest.mark.parametrize(
    "row, word",
    [
        ([0.8, 10.0, float("nan"), 37.5, 37.5, 1.0], "F = nan"),
        ([0.8, 10.0, -1.0, 37.5, 37.5, 1.0], "F = -1.0"),
        ([12.0, 10.0, 3.0, 37.5, 37.5, 1.0], "h = 10.0: must be a finite number > a"),
        ([0.8, 10.0, 3.0, 37.5, 37.5, 5.0], "e2 = 5.0"),
    ],
)
def test_the_served_model_refuses_inputs_the_fe_could_not_have_made(trained, row, word):
    cfg, _, _ = trained
    mlflow.set_tracking_uri(cfg["mlflow"]["tracking_uri"])
    served = mlflow.pyfunc.load_model(f"models:/{cfg['mlflow']['registered_model']}/latest")
    with pytest.raises(Exception, match=re.escape(word)):
        served.predict(pd.DataFrame([row], columns=list(INPUTS)))


def test_a_config_whose_physics_differs_from_the_datasets_is_refused_not_relabelled(small_dataset, tmp_path):
    from surrogate.training import run

    cfg = compose_config(
        "+experiment=small",
        f"paths.dataset={small_dataset}",
        "generate.n_cases=16",
        "generate.chunk_size=4",
        "material.E=50",
        f"mlflow.tracking_uri=sqlite:///{tmp_path / 'm.db'}",
        f"paths.models={tmp_path / 'models'}",
    )
    with pytest.raises(ValueError, match="not as in this config: material"):
        run(cfg)
    assert not (tmp_path / "models").exists()


@pytest.mark.slow
@pytest.mark.parametrize("when", ["ckpt/best.ckpt", "reports/metrics.json"])  # in its fit, or past its tests
def test_a_training_killed_outright_is_marked_killed_and_registers_nothing(small_dataset, tmp_path, when):
    db = tmp_path / "m.db"
    args = [sys.executable, "train.py", "+experiment=small", f"paths.dataset={small_dataset}", "generate.n_cases=16"]
    args += ["generate.chunk_size=4", "trainer.max_epochs=100", "train.capacity_cv.folds=0", "train.progress=false"]
    args += [f"mlflow.tracking_uri=sqlite:///{db}", f"paths.models={tmp_path / 'models'}"]
    args += [f"paths.reports={tmp_path / 'reports'}", f"paths.checkpoints={tmp_path / 'ckpt'}"]
    proc = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    client = mlflow.MlflowClient(tracking_uri=f"sqlite:///{db}")
    deadline = time.time() + 120
    while time.time() < deadline and not (tmp_path / when).exists():
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    exp = client.get_experiment_by_name("finray-surrogate")
    (killed,) = client.search_runs([exp.experiment_id], filter_string="tags.role = 'surrogate'")
    assert killed.info.status == "RUNNING" and not client.search_model_versions("name = 'finray-surrogate'")
    done = subprocess.run([*args[:-6], "trainer.max_epochs=1", *args[-5:]], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    assert client.get_run(killed.info.run_id).info.status == "KILLED"
    versions = client.search_model_versions("name = 'finray-surrogate'")
    assert [v.run_id for v in versions] != [killed.info.run_id] and len(versions) == 1
    assert (tmp_path / "models" / "surrogate.pt").exists()


@pytest.mark.parametrize("head_width, capacity_width, widths", [(8, None, (8, 8)), (16, 8, (16, 8)), (8, 16, (8, 16))])
def test_the_quality_and_capacity_heads_have_widths_of_their_own(head_width, capacity_width, widths):
    torch.manual_seed(0)
    net = Surrogate(width=32, head_width=head_width, capacity_width=capacity_width, ensemble=2).eval()
    member = net.members[0]
    assert member.flank.net[0].out_features == 32
    assert (member.scalars[0].out_features, member.capacity[0].out_features) == widths
    x = torch.tensor([[0.8, 10.0, 2.0, 30.0, 30.0, 1.0], [1.2, 20.0, 4.0, 20.0, 40.0, 0.5]])
    with torch.no_grad():
        scalars, (mean, spread) = net.search_heads(x)  # one stack, the narrower head padded with zero units
        assert torch.allclose(scalars, net.quality_head(x), atol=1e-6)
        assert torch.allclose(mean, net.log_capacity(x)[0], atol=1e-6)
        assert torch.allclose(spread, net.log_capacity(x)[1], atol=1e-6)
        again = Surrogate(**net.config)  # what loading a saved model builds
        again.load_state_dict(net.state_dict())
        assert torch.equal(again.eval()(x).flank, net(x).flank)
        assert torch.equal(again(x).feasible, net(x).feasible)
    with pytest.raises(ValueError, match="model.head_width = 0"):
        Surrogate(head_width=0)
    with pytest.raises(ValueError, match="model.capacity_width = 2.5"):
        Surrogate(capacity_width=2.5)


def test_the_fit_leaves_the_capacity_heads_to_be_trained_apart(small_dataset):
    torch.manual_seed(0)
    module = _tiny_fit(small_dataset, 2, [])  # one step's weight decay would move them too
    torch.manual_seed(0)
    fresh = _tiny_fit(small_dataset, 0, [])  # the same seed: the weights the fit started from
    for (name, trained), (_, start) in zip(module.state_dict().items(), fresh.state_dict().items()):
        if ".capacity." in name:
            assert torch.equal(trained, start), name
    assert not torch.equal(module.net.members[0].flank.net[0].weight, fresh.net.members[0].flank.net[0].weight)


def test_the_batch_loader_gives_the_batches_a_shuffling_loader_collates_in_their_order():
    rows = TrainingData(
        torch.arange(70.0)[:, None].repeat(1, 6),
        torch.zeros(70, 3, 2),
        torch.zeros(70, 4),
        torch.ones(70, 4),
        torch.zeros(70, 2),
    )
    fast = batch_loader(rows, 16, seed=3)
    collated = DataLoader(TensorDataset(*rows), batch_size=16, shuffle=True, generator=torch.Generator().manual_seed(3))
    for _ in range(3):  # epoch after epoch, the same permutations
        for ours, theirs in zip(fast, collated, strict=True):
            assert all(torch.equal(a, b) for a, b in zip(ours, theirs, strict=True))
    in_order = [b[0][:, 0] for b in batch_loader(rows, 16, seed=None)]
    assert torch.equal(torch.cat(in_order), torch.arange(70.0)) and len(in_order) == 5


def test_a_gp_kernel_for_many_outputs_is_learned_on_their_leading_principal_components():
    from surrogate.baseline_fits import kernel_targets

    rng = np.random.default_rng(0)
    modes = rng.standard_normal((3, 128)) * np.array([[10.0], [3.0], [1.0]])  # three shapes of the flank
    y = 5.0 + rng.standard_normal((300, 3)) @ modes + 1e-3 * rng.standard_normal((300, 128))
    pcs = kernel_targets(y, 8)
    assert pcs.shape == (300, 8)
    variance = pcs.var(axis=0)
    assert np.all(np.diff(variance) <= 0) and variance[:3].sum() > 0.999 * variance.sum()
    # the components span the centred outputs: projecting back loses only the noise
    back = np.linalg.lstsq(pcs, y - y.mean(axis=0), rcond=None)[0]
    assert np.abs(pcs @ back - (y - y.mean(axis=0))).max() < 0.02
    few = rng.standard_normal((300, 4))
    column = few[:, 0]
    assert kernel_targets(few, 8) is few and kernel_targets(column, 8) is column


def test_a_trainer_logs_its_devices_but_not_lightnings_advertisement(caplog):
    from surrogate.progress import without_lightning_tips

    without_lightning_tips()
    without_lightning_tips()  # once is enough: no second filter
    with caplog.at_level(logging.INFO):
        L.Trainer(logger=False, enable_progress_bar=False, enable_model_summary=False, accelerator="cpu")
    messages = [r.getMessage() for r in caplog.records]
    assert any("GPU available" in m for m in messages)
    assert not any("Tip" in m or "litlogger" in m for m in messages)
    assert len(logging.getLogger("lightning.pytorch.utilities.rank_zero").filters) == 1


def test_logging_a_dataset_with_integer_columns_warns_of_nothing(tmp_path, recwarn):
    import warnings

    from surrogate.tracking import log_dataset

    previous = mlflow.get_tracking_uri()
    mlflow.set_tracking_uri(f"sqlite:///{tmp_path / 'mlflow.db'}")
    try:
        with mlflow.start_run() as run:
            pass
        df = pd.DataFrame({"case_id": [0, 0, 1], "F": [1.0, 2.0, 1.5], "flank": [None, None, None]})
        warnings.simplefilter("always")
        log_dataset(run.info.run_id, df, str(tmp_path), "0123456789abcdef", "tiny")
        said = [str(w.message) for w in recwarn]
        assert not [m for m in said if "Inferred schema" in m or "interpreted in multiple ways" in m]
        inputs = mlflow.get_run(run.info.run_id).inputs.dataset_inputs
        assert [d.dataset.name for d in inputs] == ["tiny"]
    finally:
        mlflow.set_tracking_uri(previous)


def test_mlflow_artifact_bar_is_off_off_a_terminal_and_a_users_setting_wins(monkeypatch):
    from surrogate.tracking import _artifact_bar_on_a_terminal_only

    key = "MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR"
    monkeypatch.delenv(key, raising=False)
    with _artifact_bar_on_a_terminal_only():  # pytest's stderr is no terminal
        assert os.environ[key] == "false"
    assert key not in os.environ
    monkeypatch.setenv(key, "true")
    with _artifact_bar_on_a_terminal_only():
        assert os.environ[key] == "true"
    assert os.environ[key] == "true"

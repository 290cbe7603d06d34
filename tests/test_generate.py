"""The dataset factory: plans, resume after SIGKILL, Dask equals local, DVC, bad config."""

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import CONF, ROOT, compose_config

from surrogate.data import SCHEMA, DatasetError, load_dataset, read_manifest
from surrogate.generate import Settings, generate, plan_samples

REPRODUCIBLE = [c.name for c in SCHEMA if c.name not in ("wall_time", "flank_x", "flank_y")]


def assert_same_rows(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Equal rows in every column but wall_time (a measurement), flanks included, NaN = NaN."""
    assert list(a.sample_id) == list(b.sample_id)
    pd.testing.assert_frame_equal(a[REPRODUCIBLE], b[REPRODUCIBLE], check_exact=True)
    assert all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a.flank, b.flank))


def test_plans_are_deterministic_and_cover_the_box():
    gen = compose_config("+experiment=small")["generate"]
    s = Settings.from_config(gen)
    a, b = plan_samples(s), plan_samples(s)
    pd.testing.assert_frame_equal(a, b)
    K = s.forces_per_case
    assert list(a.sample_id) == list(range(s.n_cases * K))
    assert list(a.case_id) == list(np.repeat(np.arange(s.n_cases), K))
    # a case's rows share its design and object; its forces spread over the range, one in each
    # of K equal strata, and shifted per case: no two cases share a force grid
    per_case = a.groupby("case_id")
    assert (per_case[["a", "h", "a1", "a2", "e2"]].nunique() == 1).all().all()
    strata = np.floor((a["F"] - s.force[0]) / (s.force[1] - s.force[0]) * K).astype(int)
    assert (strata.groupby(a.case_id).nunique() == K).all()
    assert a.groupby("case_id")["F"].min().nunique() == s.n_cases
    for key, (lo, hi) in {"a": s.a, "h": s.h, "F": s.force, "a1": s.a1, "a2": s.a2, "e2": s.e2}.items():
        assert a[key].between(lo, hi).all()
    lhs = plan_samples(Settings.from_config(gen | {"plan": "lhs"})).drop_duplicates("case_id")
    # a Latin hypercube puts exactly one case in each of n equal strata of every axis
    strata = np.floor((lhs["a"] - s.a[0]) / (s.a[1] - s.a[0]) * len(lhs)).astype(int)
    assert sorted(strata) == list(range(len(lhs)))
    other = plan_samples(Settings.from_config(gen | {"seed": 1}))
    assert not np.allclose(other["a"], a["a"])


def test_grid_plan_is_the_papers_regular_grid():
    gen = compose_config("+experiment=small")["generate"]
    objects = [{"name": "pringles", "a1": 37.5, "a2": 37.5, "e2": 1.0}, {"name": "box", "a1": 20, "a2": 40, "e2": 0.2}]
    s = Settings.from_config(gen | {"plan": "grid", "objects": objects})
    df = plan_samples(s)
    assert len(df) == 2 * len(s.grid["a"]) * len(s.grid["h"]) * len(s.grid["F"])
    assert df.case_id.nunique() == 2 * len(s.grid["a"]) * len(s.grid["h"])  # one trace per (object, a, h)
    assert (df.groupby("case_id")["F"].apply(list) == [list(s.grid["F"])] * df.case_id.nunique()).all()
    assert set(df.object) == {"pringles", "box"}
    assert sorted(set(df.a)) == list(s.grid["a"]) and sorted(set(df.F)) == list(s.grid["F"])
    # The Sobol plan's size, forces per case and seed do not make its rows: the stored grid stands.
    other = Settings.from_config(
        gen | {"plan": "grid", "objects": objects, "n_cases": 7, "forces_per_case": 3, "seed": 9}
    )
    assert other.plan_hash() == s.plan_hash()
    assert Settings.from_config(gen | {"plan": "grid", "objects": objects[:1]}).plan_hash() != s.plan_hash()
    assert Settings.from_config(gen | {"n_cases": 7}).plan_hash() != Settings.from_config(gen).plan_hash()


def test_small_dataset_schema_and_manifest(small_dataset):
    df = load_dataset(small_dataset)
    assert len(df) == 64 and df.sample_id.is_unique
    assert set(df.status) <= {"ok", "overshot", "failed"}
    assert df.flank.iloc[0].shape == (64, 2)
    m = read_manifest(small_dataset)
    assert m["complete"] and sum(m["counts"].values()) == 64
    assert m["n_rows"] == 64 and m["n_cases"] == 16 == df.case_id.nunique()
    # the rows of a case come from one trace: one capacity, one Newton count
    per_case = df.groupby("case_id")
    assert (per_case[["capacity", "capacity_exact", "iterations"]].nunique(dropna=False) == 1).all().all()
    assert m["material"]["name"] == "TPU 95A" and m["package_version"]
    assert (df.physics_hash == m["physics_hash"]).all()
    ok = df[df.status == "ok"]
    assert (ok.quality > 0).all() and np.allclose(ok.contact_force, ok.F, rtol=5e-3)


def test_rerun_of_a_finished_dataset_does_nothing(small_dataset):
    cfg = compose_config(
        "+experiment=small",
        f"paths.dataset={small_dataset}",
        "generate.n_cases=16",
        "generate.n_jobs=1",
        "generate.chunk_size=4",
    )
    before = {p.name: p.stat().st_mtime_ns for p in small_dataset.glob("*.parquet")}
    summary = generate(cfg, progress=False)
    assert summary.computed == 0
    assert {p.name: p.stat().st_mtime_ns for p in small_dataset.glob("*.parquet")} == before


@pytest.mark.slow
@pytest.mark.parametrize("after", [1, 5])
def test_sigkill_then_rerun_gives_exactly_the_uninterrupted_rows(small_dataset, tmp_path, after):
    out = tmp_path / "killed"
    args = [
        sys.executable,
        "-m",
        "surrogate.generate",
        "+experiment=small",
        f"paths.dataset={out}",
        "generate.n_cases=16",
        "generate.n_jobs=2",
        "generate.chunk_size=2",
    ]
    proc = subprocess.Popen(
        args, cwd=ROOT, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    deadline = time.time() + 120
    while time.time() < deadline and len(list(out.glob("chunk_*.parquet"))) < after:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = len(list(out.glob("chunk_*.parquet")))
    assert after <= done < 8, "the kill should land part-way"
    assert not read_manifest(out)["complete"]
    with pytest.raises(DatasetError, match="not finished"):
        load_dataset(out)
    subprocess.run(args, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    assert_same_rows(load_dataset(out), load_dataset(small_dataset))


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_rows(small_dataset, tmp_path):
    out = tmp_path / "dask"
    cfg = compose_config(
        "+experiment=small",
        f"paths.dataset={out}",
        "generate.n_cases=16",
        "generate.chunk_size=4",
        "generate.scheduler=dask",
        "generate.n_jobs=2",
    )
    generate(cfg, progress=False)
    assert_same_rows(load_dataset(out), load_dataset(small_dataset))


@pytest.mark.parametrize(
    "override, word",
    [
        ("generate.plan=foo", "generate.plan = 'foo'"),
        ("generate.scheduler=ray", "generate.scheduler = 'ray'"),
        ("generate.n_cases=0", "generate.n_cases = 0"),
        ("generate.forces_per_case=0", "generate.forces_per_case = 0"),
        ("+generate.n_samples=64", "generate.n_samples: renamed"),
        ("generate.force=[-1.0,2.0]", r"generate.force = \[-1.0, 2.0\]"),
        ("generate.design.h=[8.0,4.0]", r"generate.design.h = \[8.0, 4.0\]"),
        ("generate.object.e2=[0.5,3.0]", "generate.object.e2"),
        ("generate.plan=grid", "plan grid needs named objects"),
        ("generate.scheduler=dask generate.address=tcp://127.0.0.1:9", "no Dask scheduler answered"),
    ],
)
def test_bad_config_fails_before_any_work(tmp_path, override, word):
    out = tmp_path / "bad"
    cfg = compose_config("+experiment=small", f"paths.dataset={out}", *override.split())
    with pytest.raises(ValueError, match=word):
        generate(cfg, progress=False)
    assert not list(out.glob("chunk_*"))


def test_cli_reports_bad_config_in_one_line(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "surrogate.generate",
            "+experiment=small",
            f"paths.dataset={tmp_path}",
            "generate.n_jobs=0",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "generate.n_jobs = 0: must be an integer >= 1" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_output_folder_of_another_plan_is_refused(small_dataset):
    cfg = compose_config(
        "+experiment=small",
        f"paths.dataset={small_dataset}",
        "generate.n_cases=16",
        "generate.chunk_size=4",
        "generate.seed=7",
    )
    with pytest.raises(ValueError, match="another plan or physics"):
        generate(cfg, progress=False)


def test_load_dataset_errors(small_dataset, tmp_path):
    with pytest.raises(DatasetError, match="no such dataset"):
        load_dataset(tmp_path / "nope")
    with pytest.raises(DatasetError, match="another material"):
        load_dataset(small_dataset, physics_hash="0" * 16)
    import pyarrow.parquet as pq

    broken = tmp_path / "broken"
    shutil.copytree(small_dataset, broken)
    first = sorted(broken.glob("chunk_*.parquet"))[0]
    pq.write_table(pq.read_table(first).drop(["quality"]), first)
    with pytest.raises(DatasetError, match="'quality' is missing"):
        load_dataset(broken)
    retyped = tmp_path / "retyped"
    shutil.copytree(small_dataset, retyped)
    for f in retyped.glob("chunk_*.parquet"):
        t = pq.read_table(f)
        i = t.schema.get_field_index("iterations")
        pq.write_table(t.set_column(i, "iterations", t.column("iterations").cast("float64")), f)
    with pytest.raises(DatasetError, match="'iterations' has type double"):
        load_dataset(retyped)


@pytest.mark.slow
def test_dvc_repro_builds_the_dataset_on_a_fresh_clone(tmp_path):
    clone = tmp_path / "clone"
    files = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    for f in files:
        if (ROOT / f).is_file():
            (clone / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / f, clone / f)
    (clone / "params.yaml").write_text("experiment: small\n")
    subprocess.run(["git", "init", "-q"], cwd=clone, check=True)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}")
    proc = subprocess.run(
        [str(Path(sys.executable).parent / "dvc"), "repro", "generate"],
        cwd=clone,
        env=env,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr + proc.stdout
    df = load_dataset(clone / "data" / "fe" / "small")
    gen = compose_config("+experiment=small")["generate"]
    assert len(df) == gen["n_cases"] * gen["forces_per_case"]
    assert (clone / "dvc.lock").exists()


def test_every_experiment_composes():
    for path in sorted((CONF / "experiment").glob("*.yaml")):
        cfg = compose_config(f"+experiment={path.stem}")
        Settings.from_config(cfg["generate"])


def test_progress_off_a_terminal_is_log_lines_not_a_bar(tmp_path, caplog, capsys):
    import logging

    cfg = compose_config("+experiment=small", f"paths.dataset={tmp_path / 'd'}", "generate.n_cases=8")
    cfg["generate"] |= {"n_jobs": 1, "chunk_size": 2}
    with caplog.at_level(logging.INFO, logger="surrogate.generate"):
        generate(cfg, progress=True)  # pytest's stderr is no terminal
    lines = [r.getMessage() for r in caplog.records if "rows/s, about" in r.getMessage()]
    assert len(lines) == 4 and "32/32 rows (100%)" in lines[-1]
    assert "\r" not in capsys.readouterr().err

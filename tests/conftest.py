"""Shared fixtures: the default can-like object, composed configs, a small generated dataset."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

from surrogate import FinRayDesign, Superquadric
from surrogate.jobs import compose_config, config_dir

# CI runs the property tests on a fixed set of examples, so that a red CI is reproducible.
settings.register_profile("ci", derandomize=True, deadline=None)
if os.environ.get("CI"):
    settings.load_profile("ci")

ROOT = Path(__file__).resolve().parents[1]
CONF = config_dir()
# The feasibility threshold of the tests' searches on the small trained model (1 epoch): it reaches
# P(feasible) 0.93 at best, under predict_design's default (surrogate.queries.MIN_FEASIBLE).
SMALL_MIN_FEASIBLE = 0.9


@pytest.fixture(scope="session")
def can() -> Superquadric:
    return Superquadric(37.5, 37.5, 1.0)


@pytest.fixture(scope="session")
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def stiff_design() -> FinRayDesign:
    return FinRayDesign(1.0, 10.0)


@pytest.fixture(scope="session")
def small_dataset(tmp_path_factory) -> Path:
    """A 64-row dataset of the `small` experiment (16 cases of 4 forces), made once per session with one worker."""
    from surrogate.generate import generate

    out = tmp_path_factory.mktemp("data") / "small"
    cfg = compose_config(
        "+experiment=small",
        f"paths.dataset={out}",
        "generate.n_cases=16",
        "generate.n_jobs=1",
        "generate.chunk_size=4",
    )
    generate(cfg, progress=False)
    return out


@pytest.fixture(scope="session")
def trained(small_dataset, tmp_path_factory):
    """One real run of train.py's job on the 64-row dataset: 1 epoch, everything to tmp."""
    from surrogate.training import run

    tmp = tmp_path_factory.mktemp("run")
    uri = f"sqlite:///{tmp / 'mlflow.db'}"
    cfg = compose_config(
        "+experiment=small",
        f"paths.dataset={small_dataset}",
        "generate.n_cases=16",
        "generate.chunk_size=4",
        "trainer.max_epochs=1",
        "+trainer.limit_train_batches=2",
        f"mlflow.tracking_uri={uri}",
        f"paths.models={tmp / 'models'}",
        f"paths.reports={tmp / 'reports'}",
        f"paths.checkpoints={tmp / 'ckpt'}",
        "train.progress=false",
    )
    results = run(cfg)
    return cfg, results, tmp

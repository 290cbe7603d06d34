"""MLflow bookkeeping of a training run: what the run is called, the dataset it read, the
baselines as runs of their own beside it, and the registered model with its alias.

The rule for the alias (`mlflow.alias`, `champion` for the tpu95a experiment): only a run of the
experiment as configured moves it. A sweep (Hydra multirun) never does, nor a run whose command
line changes anything but where it runs and logs, unless that command line sets mlflow.alias
itself. So a test, a smoke run or a sweep leaves models:/finray-surrogate@champion where it was.
"""

from __future__ import annotations

import contextlib
import logging
import os
import socket
import sys
import warnings
from pathlib import Path
from typing import Any

import pandas as pd

log = logging.getLogger(__name__)

__all__ = [
    "hydra_job",
    "process_tags",
    "artifact_location",
    "experiment_id",
    "mark_orphaned_runs",
    "run_name",
    "champion_alias",
    "log_dataset",
    "log_baseline_run",
    "register",
]

EXPERIMENT_KIND = "custom_model_development"  # the MLflow UI opens this experiment in its model-training view
# Overrides that change where a run computes or logs, not the model it makes.
NEUTRAL_OVERRIDES = (
    "+experiment=",
    "mlflow.",
    "generate.n_jobs=",
    "generate.scheduler=",
    "generate.address=",
    "train.progress=",
    "train.capacity_cv.n_jobs=",
)


def hydra_job() -> tuple[list[str], bool, str]:
    """The command-line overrides of the running Hydra job, whether it is one of a sweep, and its
    name in the sweep (`0_model.width=32`); ([], False, "") outside a Hydra app, as when
    `training.run` is called from Python."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if not HydraConfig.initialized():
        return [], False, ""
    hc = HydraConfig.get()
    multirun = hc.mode == RunMode.MULTIRUN
    job = f"{hc.job.num}_{hc.job.override_dirname}".rstrip("_") if multirun else ""
    return list(hc.overrides.task), multirun, job.replace("/", "-")


def process_tags() -> dict[str, str]:
    """Which process runs a training run, so that a later run can tell that it was killed."""
    return {"host": socket.gethostname(), "pid": str(os.getpid())}


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)  # no signal: only asks whether the process exists
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's: alive
    return True


def mark_orphaned_runs(client: Any, experiment_id: str, current: str) -> list[str]:
    """Mark as KILLED the runs of this host still RUNNING whose process is gone (a SIGKILL or a
    power cut leaves no chance to say so). Returns their ids."""
    host, orphans = socket.gethostname(), []
    for r in client.search_runs([experiment_id], filter_string="attributes.status = 'RUNNING'"):
        pid = r.data.tags.get("pid", "")
        if r.info.run_id == current or r.data.tags.get("host") != host or not pid.isdigit():
            continue
        if not _alive(int(pid)):
            client.set_terminated(r.info.run_id, status="KILLED")
            orphans.append(r.info.run_id)
            log.warning("MLflow run %s (pid %s) was killed before it finished: marked KILLED", r.info.run_name, pid)
    return orphans


def run_name(name: str, overrides: list[str]) -> str:
    """The experiment's name and what the command line changed: `tpu95a model.width=128`."""
    changed = [o for o in overrides if not o.startswith(("+experiment=", "mlflow."))]
    return " ".join([name, *changed])


def champion_alias(alias: str | None, overrides: list[str], multirun: bool) -> str | None:
    """The alias this run may set on the version it registers (None: it leaves the alias be)."""
    if not alias:
        return None
    if multirun:
        log.info("a sweep's run: the alias %r stays where it is", alias)
        return None
    if any(o.startswith("mlflow.alias=") for o in overrides):
        return alias  # asked for in so many words
    changed = [o for o in overrides if not o.startswith(NEUTRAL_OVERRIDES)]
    if changed:
        log.info("this run changes %s: the alias %r stays where it is (set mlflow.alias to move it)", changed, alias)
        return None
    return alias


def artifact_location(tracking_uri: str, experiment: str) -> str | None:
    """Where a new experiment's run artifacts go: mlruns/EXPERIMENT beside its sqlite database.

    MLflow's own default is ./mlruns under the working directory, whichever database holds the
    runs: a run tracked in a temporary database (a test's, a benchmark's) left its model and plots
    in the repository's mlruns/, orphaned once the database was gone. None for other stores (a
    tracking server decides for itself).
    """
    if not tracking_uri.startswith("sqlite:///"):
        return None
    database = Path(tracking_uri.removeprefix("sqlite:///")).resolve()
    return str(database.parent / "mlruns" / experiment)


def experiment_id(client: Any, tracking_uri: str, name: str) -> str:
    """The id of the experiment `name` in `client`'s store, created (artifacts as `artifact_location`) when missing."""
    found = client.get_experiment_by_name(name)
    if found is not None:
        return found.experiment_id
    return client.create_experiment(name, artifact_location=artifact_location(tracking_uri, name))


def set_experiment_kind(client: Any, experiment_id: str) -> None:
    """Tag the experiment as model training, so that `mlflow ui` does not open it as a GenAI app."""
    client.set_experiment_tag(experiment_id, "mlflow.experimentKind", EXPERIMENT_KIND)


def log_dataset(run_id: str, df: pd.DataFrame, source: str, digest: str, name: str) -> Any:
    """Log the FE dataset as the run's training input (its scalar columns; digest: the manifest
    hash, which names the plan and the physics). Returns the MLflow dataset, for other runs."""
    import mlflow

    scalar = [c for c in df.columns if c != "flank"]
    with warnings.catch_warnings():
        # MLflow registers its local-file source class twice and then warns that a path could be either.
        warnings.filterwarnings("ignore", "The specified dataset source can be interpreted in multiple ways")
        # The case id and the counts are integers, and no row lacks them: MLflow's hint about
        # integer columns that cannot hold a missing value is about serving inputs, not this record.
        warnings.filterwarnings("ignore", "Hint: Inferred schema contains integer column")
        dataset = mlflow.data.from_pandas(df[scalar], source=str(Path(source).resolve()), name=name, digest=digest[:36])
        with mlflow.start_run(run_id=run_id):
            mlflow.log_input(dataset, context="training")  # where MLflow infers the schema
    # Leaving the block ended the run (FINISHED): it is not until it is registered.
    mlflow.MlflowClient().update_run(run_id, status="RUNNING")
    return dataset


def log_baseline_run(
    experiment_id: str, name: str, kind: str, metrics: dict[str, float], dataset: Any, surrogate_run: str
) -> str:
    """A baseline's test metrics as a run of its own (same metric names as the surrogate's run),
    tagged with the surrogate run it belongs to. Returns its run id."""
    import mlflow

    tags = {"role": "baseline", "baseline": kind, "surrogate_run": surrogate_run}
    with mlflow.start_run(experiment_id=experiment_id, run_name=f"{name} [{kind} baseline]", tags=tags) as run:
        mlflow.log_metrics(metrics)
        mlflow.log_input(dataset, context="training")
    return run.info.run_id


SERVED_IMPORTS = ("mlflow", "numpy", "pandas", "scipy", "torch", "surrogate")  # what mlflow_model.py loads


def served_requirements() -> list[str]:
    """The served model's pip requirements: the packages it imports, pinned at the installed versions.

    Given, MLflow does not infer them, which it does by loading the model in a subprocess: 10 of a
    registration's 12 s with warm imports (measured), more on a fresh clone. Its inference had also
    left torch out. Local version labels are dropped (torch 2.13.0+cpu pins torch==2.13.0). A
    package run from a source tree, not installed, has no version to pin: it is left out, with a warning.
    """
    from importlib.metadata import PackageNotFoundError, version

    pins = []
    for name in SERVED_IMPORTS:
        try:
            pins.append(f"{name}=={version(name).split('+')[0]}")  # the public version: no local label
        except PackageNotFoundError:
            log.warning("%s is not installed as a package: the served model's requirements leave it out", name)
    return pins


@contextlib.contextmanager
def _artifact_bar_on_a_terminal_only():
    """MLflow draws a bar while it downloads the artifacts it logged (to check the input example):
    off a terminal that is carriage returns in a log, so there it is off, as the fit's own bar is.
    A user's MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR wins."""
    key = "MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR"
    if key in os.environ or sys.stderr.isatty():
        yield
        return
    os.environ[key] = "false"
    try:
        yield
    finally:
        os.environ.pop(key, None)


def register(
    run_id: str,
    model_dir: str,
    registered_model: str,
    example: pd.DataFrame,
    output: pd.DataFrame,
    *,
    alias: str | None,
    description: str,
) -> str:
    """Log the model as an MLflow pyfunc (models-from-code: nothing pickled), register it with a
    description, and point `alias` at the new version when given. Returns the version."""
    import mlflow
    from mlflow import MlflowClient
    from mlflow.models import infer_signature

    with mlflow.start_run(run_id=run_id), _artifact_bar_on_a_terminal_only():
        info = mlflow.pyfunc.log_model(
            name="model",
            python_model=str(Path(__file__).with_name("mlflow_model.py")),
            artifacts={"model_dir": str(model_dir)},
            signature=infer_signature(example, output),
            input_example=example,
            pip_requirements=served_requirements(),
            registered_model_name=registered_model,
        )
    version = str(info.registered_model_version)
    client = MlflowClient()
    client.update_registered_model(
        registered_model,
        description="Fin-ray finger surrogate (TPU 95A): (a, h, F, a1, a2, e2) -> deformed flank, w_G, "
        "P(feasible), capacity, max stress, contact force, each with its ensemble spread. "
        "The model `make train` made is the alias @champion.",
    )
    client.update_model_version(registered_model, version, description=description)
    if alias:
        client.set_registered_model_alias(registered_model, alias, version)
        log.info("registered %s version %s as @%s", registered_model, version, alias)
    return version

"""The surrogate a design query runs on, and which one it is: a model folder (models/tpu95a by
default, found from any working directory) or an MLflow registry URI
(models:/finray-surrogate@champion), loaded once per file version."""

from __future__ import annotations

import os
import warnings
from functools import lru_cache
from pathlib import Path

from .generate_settings import physics_hash
from .model import Surrogate
from .model_files import ModelFileError, load_model, trained_physics
from .paths import project_path
from .queries import physics
from .simulate import FE_REVISION

__all__ = ["DEFAULT_MODEL", "CHAMPION_URI", "load_selector_model", "default_model", "refuse_stale_model"]

DEFAULT_MODEL = Path("models") / "tpu95a"
CHAMPION_URI = "models:/finray-surrogate@champion"  # the alias `make train` sets on what it registers
PROJECT_TRACKING_DB = "mlflow.db"  # surrogate/conf/config.yaml's mlflow.tracking_uri, from the project root


def default_model() -> str:
    """The model a query runs on when none is named: $SURROGATE_MODEL, else models/tpu95a (from
    the working directory, else from the project root)."""
    return os.environ.get("SURROGATE_MODEL") or str(project_path(DEFAULT_MODEL))


def load_selector_model(model: str | Path | None = None) -> tuple[Surrogate, dict]:
    """The surrogate (gradients off: a search differentiates in the inputs only) and its metadata,
    from a model folder or file, or an MLflow model URI (models:/NAME@ALIAS, models:/NAME/VERSION,
    runs:/ID/model); `default_model()` when None. meta["source"] says which model it is (path or
    registry version, and the dataset's hash). A folder is re-read when its files change."""
    name = default_model() if model is None else str(model)
    if name.startswith(("models:/", "runs:/")):
        net, meta = _from_mlflow(name)
    else:
        path = project_path(name)
        file = path / "surrogate.pt" if path.is_dir() else path
        stamp = tuple(f.stat().st_mtime_ns if f.exists() else 0 for f in (file, file.parent / "metadata.json"))
        net, meta = _from_folder(str(path), stamp)
    refuse_stale_model(meta)
    return net, meta


def refuse_stale_model(meta: dict) -> None:
    """Refuse a model whose training data another revision of the FE made (ValueError).

    meta: the model's metadata (`load_model`). Its dataset's physics hash (the second half of
    data.manifest_hash) must be that of its own material, geometry and grasp options under this
    solver: its answers would be another FE's, and against this FE's optima its regrets would
    measure the solver change. Every model a design query loads is checked (`load_selector_model`).
    """
    trained = trained_physics(meta)
    now = physics_hash(*physics(meta))
    if trained != now:
        raise ValueError(
            f"the model trained on {meta['data']['path']} has physics hash {trained}, but its material, geometry "
            f"and grasp options under this FE (revision {FE_REVISION}) give {now}: its data came from another "
            "solver; regenerate the dataset and retrain (make train) before using it"
        )


@lru_cache(maxsize=8)
def _from_folder(path: str, stamp: tuple[int, int]) -> tuple[Surrogate, dict]:
    net, meta = load_model(path)
    net.requires_grad_(False)
    meta = dict(meta, source=_described(path, meta))
    return net, meta


def _from_mlflow(uri: str) -> tuple[Surrogate, dict]:
    import mlflow
    from mlflow.exceptions import MlflowException

    if not mlflow.is_tracking_uri_set():
        # The registry `make train` writes (mlflow.tracking_uri, relative to the project root),
        # wherever the query runs from; MLFLOW_TRACKING_URI or set_tracking_uri choose another.
        mlflow.set_tracking_uri(f"sqlite:///{project_path(PROJECT_TRACKING_DB).resolve()}")
    try:
        return _from_registry(uri, mlflow.get_tracking_uri())
    except MlflowException as err:
        raise ModelFileError(
            f"{uri}: not found in the MLflow registry at {mlflow.get_tracking_uri()} ({err})"
        ) from None


@lru_cache(maxsize=8)
def _from_registry(uri: str, tracking_uri: str) -> tuple[Surrogate, dict]:
    """The weights-only model file that the logged model carries, loaded as a folder would be: no
    code of the logged model runs (MLflow's pyfunc flavour would execute its mlflow_model.py)."""
    import mlflow

    with warnings.catch_warnings():  # MLflow's notices about its own internals, not about the model
        warnings.simplefilter("ignore")
        local = Path(mlflow.artifacts.download_artifacts(artifact_uri=uri))
    files = sorted(local.glob("artifacts/*/surrogate.pt"))
    if len(files) != 1:
        raise ModelFileError(f"{uri}: expected one surrogate.pt among the logged model's artifacts, found {len(files)}")
    net, meta = load_model(files[0])
    net.requires_grad_(False)
    return net, dict(meta, source=_described(_registry_name(uri), meta))


def _registry_name(uri: str) -> str:
    """A registry URI with the version it resolves to now: models:/NAME@champion (version 7)."""
    from mlflow import MlflowClient

    if not uri.startswith("models:/"):
        return uri
    client = MlflowClient()
    rest = uri.removeprefix("models:/")
    if "@" in rest:
        name, alias = rest.split("@", 1)
        version = client.get_model_version_by_alias(name, alias).version
    else:
        name, _, version = rest.partition("/")
        if version == "latest":
            version = max(int(v.version) for v in client.search_model_versions(f"name = '{name}'"))
    return f"{uri} (version {version})"


def _described(where: str, meta: dict) -> str:
    data = meta.get("data", {})
    return f"{where}, trained on {data.get('path', '?')} (dataset {data.get('manifest_hash', '?')})"

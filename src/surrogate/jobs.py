"""The Hydra side of every job (generate, train, evaluate): where the configs are, the config composed
as a command line would, and the one entry that turns a bad value into one line and exit code 2."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["config_dir", "compose_config", "hydra_entry", "path_of", "PATHS", "compiling_fe_kernels"]

# The keys of the `paths` group (surrogate/conf/paths/default.yaml), the one place for folders.
PATHS = ("dataset", "models", "reports", "checkpoints", "optimum", "lookup")


def config_dir() -> Path:
    """The Hydra config folder: $SURROGATE_CONF when set (a copy of the package's to edit), else the
    package's own `surrogate/conf` (package data: it is there in a wheel install too)."""
    if os.environ.get("SURROGATE_CONF"):
        return Path(os.environ["SURROGATE_CONF"]).resolve()
    return Path(__file__).resolve().parent / "conf"


def path_of(cfg: dict, key: str) -> Path:
    """The folder `paths.KEY` of a resolved config (one of PATHS).

    Raises:
        ValueError: the key is empty or not a string (a folder must be named).
    """
    value = cfg["paths"][key]
    if not isinstance(value, str) or not value.strip():
        raise ValueError(f"paths.{key} = {value!r}: must name a folder")
    return Path(value)


def compose_config(*overrides: str) -> dict:
    """The config `python train.py OVERRIDES` would run with, resolved to a plain dict."""
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    with initialize_config_dir(config_dir=str(config_dir()), version_base="1.3"):
        cfg = compose("config", overrides=list(overrides))
    return OmegaConf.to_container(cfg, resolve=True)  # type: ignore[return-value]


def hydra_entry(job: Callable[[dict], Any], prog: str) -> None:
    """Run job(resolved config dict) as a Hydra app on the config folder's config.yaml; a ValueError
    (bad config or input) ends it with one line on stderr and exit code 2 instead of a traceback."""
    import hydra
    from omegaconf import DictConfig, OmegaConf

    @hydra.main(version_base="1.3", config_path=str(config_dir()), config_name="config")
    def _app(cfg: DictConfig) -> None:
        try:
            job(OmegaConf.to_container(cfg, resolve=True))
        except ValueError as err:
            sys.stderr.write(f"{prog}: error: {err}\n")
            raise SystemExit(2) from None

    _app()


def compiling_fe_kernels() -> subprocess.Popen:
    """A background process that compiles the FE's numba kernels into their cache (see
    `surrogate.simulate.compile_kernels`); wait() on it before the dataset's workers start.

    `python train.py` starts it before importing torch, Lightning and MLflow (one core for 28 s on a
    fresh clone): the kernels compile on the other core meanwhile, once, where otherwise each
    dataset worker compiled them for itself, 15 s of both cores. A failure here is left for the
    workers to meet and report.
    """
    code = "from surrogate.simulate import compile_kernels; compile_kernels()"
    quiet = subprocess.DEVNULL
    return subprocess.Popen([sys.executable, "-c", code], stdin=quiet, stdout=quiet, stderr=quiet)

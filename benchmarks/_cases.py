"""The dataset's box (surrogate/conf/generate/default.yaml) and Sobol cases over it, for the benchmarks."""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf
from scipy.stats import qmc

from surrogate._files import trained_run
from surrogate.generate import spread_forces
from surrogate.jobs import config_dir
from surrogate.simulate import FE_REVISION

_GENERATE = OmegaConf.load(config_dir() / "generate" / "default.yaml")
BOX = {**_GENERATE.design, "F": _GENERATE.force, **_GENERATE.object}  # a, h, F, a1, a2, e2: [low, high]
PROBE = float(_GENERATE.probe)  # the dataset's capacity probe: every trace closes to PROBE x the top of F
# The main experiment's rows per trace (surrogate/conf/experiment/tpu95a.yaml)
FORCES_PER_CASE = int(OmegaConf.load(config_dir() / "experiment" / "tpu95a.yaml").generate.forces_per_case)


def sobol_cases(n: int, seed: int) -> list[dict[str, float]]:
    """n scrambled Sobol points over BOX, as {a, h, F, a1, a2, e2} in mm and N."""
    lo, hi = np.array([v[0] for v in BOX.values()]), np.array([v[1] for v in BOX.values()])
    x = qmc.scale(qmc.Sobol(d=len(BOX), scramble=True, seed=seed).random(n), lo, hi)
    return [dict(zip(BOX, row)) for row in x]


def case_forces(case: dict[str, float]) -> np.ndarray:
    """(FORCES_PER_CASE,) forces, N, of a Sobol case as the generator spreads them: its own F coordinate shifts them."""
    lo, hi = BOX["F"]
    return spread_forces(np.array([(case["F"] - lo) / (hi - lo)]), FORCES_PER_CASE, (lo, hi))[0]


def stamped(figures: dict, models: Iterable[str | Path] = ()) -> dict:
    """A benchmark's figures with the FE_REVISION they were measured on (the pages mark older ones),
    and with the MLflow run that trained each model folder in `models` they were drawn from (the
    pages mark them once one is trained again); a model not in a folder (a registry URI) is left out."""
    runs = {Path(f).as_posix(): trained_run(f) for f in models if (Path(f) / "metadata.json").exists()}
    return {**figures, **({"model_runs": runs} if runs else {}), "fe_revision": FE_REVISION}


def write_figures(path: str | Path, figures: dict, models: Iterable[str | Path] = ()) -> Path:
    """Write a benchmark's figures, `stamped` (with `models`), as JSON to `path` (its folder made), and say where."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(stamped(figures, models), indent=2))
    print(f"wrote {path}")
    return path


def median_range(values: list[float]) -> str:
    """A figure over seeds as the benchmarks print it: "median [min, max]", 4 significant digits."""
    return f"{np.median(values):.4g} [{min(values):.4g}, {max(values):.4g}]"

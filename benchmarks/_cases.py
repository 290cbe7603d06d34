"""The dataset's box (surrogate/conf/generate/default.yaml) and Sobol cases over it, for the benchmarks."""

from __future__ import annotations

import numpy as np
from omegaconf import OmegaConf
from scipy.stats import qmc

from surrogate.jobs import config_dir
from surrogate.simulate import FE_REVISION

_GENERATE = OmegaConf.load(config_dir() / "generate" / "default.yaml")
BOX = {**_GENERATE.design, "F": _GENERATE.force, **_GENERATE.object}  # a, h, F, a1, a2, e2: [low, high]
PROBE = float(_GENERATE.probe)  # the dataset's capacity probe: every trace closes to PROBE x the top of F


def sobol_cases(n: int, seed: int) -> list[dict[str, float]]:
    """n scrambled Sobol points over BOX, as {a, h, F, a1, a2, e2} in mm and N."""
    lo, hi = np.array([v[0] for v in BOX.values()]), np.array([v[1] for v in BOX.values()])
    x = qmc.scale(qmc.Sobol(d=len(BOX), scramble=True, seed=seed).random(n), lo, hi)
    return [dict(zip(BOX, row)) for row in x]


def stamped(figures: dict) -> dict:
    """A benchmark's figures with the FE_REVISION they were measured on (the pages mark older ones)."""
    return {**figures, "fe_revision": FE_REVISION}

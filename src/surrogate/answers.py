"""What predict_design answers: the DesignChoice, the NoFeasibleDesign it raises instead, and the
force up to which a model's data lets it vouch for a design."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["DesignChoice", "NoFeasibleDesign", "capacity_ceiling"]


@dataclass
class DesignChoice:
    """The chosen design and what the surrogate predicts for it.

    a, h: mm, the design to print (with verify=True the best one the FE confirms); quality,
    quality_std: w_G if the grasp holds (mean, std over the ensemble; the aggregate over a set of
    objects); score: what the search maximises, w_G as mean - risk * std (the worst or the mean
    over a set), subject to feasible_prob >= min_feasible; feasible_prob: P(F < capacity), the
    force within the finger's reach, as mean - risk * std over the ensemble, the smallest over a
    set (and over the print-tolerance stencil when one is given); flank: (64, 2) mm, or
    (n_objects, 64, 2) for a set; max_stress MPa; contact_force N; alternatives: the top k
    designs of the search; in_distribution with `reasons` when not; model: which surrogate
    answered (path or registry version, and its dataset). With verify=True: `fe` (FE results of
    the designs checked), `fe_choice` ({a, h, fe_quality}: the answer, checked), `verified`, and
    `surrogate_pick` ({a, h, quality, feasible_prob}: the search's own first choice).
    """

    a: float
    h: float
    quality: float
    quality_std: float
    feasible_prob: float
    flank: np.ndarray
    max_stress: float
    contact_force: float
    score: float
    alternatives: pd.DataFrame
    in_distribution: bool
    reasons: list[str] = field(default_factory=list)
    objects: list[str] = field(default_factory=list)
    forces: list[float] = field(default_factory=list)
    model: str = ""
    fe: pd.DataFrame | None = None
    fe_choice: dict[str, Any] | None = None
    verified: bool = False
    surrogate_pick: dict[str, float] | None = None
    latency_s: float = 0.0  # s, the search with the model loaded (verify's FE not included)


class NoFeasibleDesign(ValueError):
    """No design in the box can be vouched for: the surrogate gives none P(feasible) >=
    min_feasible, a force lies above the capacities its data measured, or (verify=True) the FE
    confirms none of the designs it checked.

    objects, forces: the query; feasible_prob: the best P(feasible) in the box (None when not
    searched); capable: (a, h) mm of the design with the most predicted capacity, capacity (N)
    that capacity (the least over a set of objects), None when not searched; fe: the FE results
    when the FE checked designs, else None.
    """

    def __init__(
        self,
        why: str,
        objects: list[str],
        forces: list[float],
        *,
        feasible_prob: float | None = None,
        capable: tuple[float, float] | None = None,
        capacity: float | None = None,
        fe: pd.DataFrame | None = None,
        ceiling: float = math.inf,
    ) -> None:
        self.objects, self.forces, self.feasible_prob = objects, forces, feasible_prob
        self.capable, self.capacity, self.fe = capable, capacity, fe
        query = ", ".join(f"{o} at {F:g} N" for o, F in zip(objects, forces))
        reach = ""
        if capable is not None and capacity is not None:
            about = f"about {capacity:.3g} N" if capacity < ceiling else f"beyond the {ceiling:g} N its data measured"
            reach = f"; the most capable design (a = {capable[0]:g} mm, h = {capable[1]:g} mm) reaches {about}"
        super().__init__(f"no feasible design for {query}: {why}{reach}")


def capacity_ceiling(meta: dict) -> float:
    """The largest force (N) whose reach the model's data measured: each FE trace probed the
    capacity up to generate.probe x the top of the force range; above it every capacity was a
    lower bound, so P(feasible) there is extrapolation. The training top force for older models."""
    return float(meta.get("capacity_ceiling") or meta.get("input_ranges", {}).get("force", (0, math.inf))[1])

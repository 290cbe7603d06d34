"""The FE check of a search's answer (verify=True): the top k designs simulated on every object,
and the best that holds, with a cautious re-ranking when none does."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import torch

from .answers import DesignChoice
from .geometry import FinRayDesign
from .model import Surrogate
from .queries import physics
from .search import _alternatives, _choice, _Found, _rank
from .simulate import simulate_grasp

CAUTIOUS_TOLERANCE = (0.05, 0.5)  # mm on (a, h): the margin verify=True falls back to


def _verified(
    choice: DesignChoice,
    net: Surrogate,
    found: _Found,
    meta: dict,
    tolerance: tuple[float, float],
    resolution: float,
    top_k: int,
) -> DesignChoice:
    """The answer after the FE checks the top k: the best that holds, with the surrogate's own
    pick in surrogate_pick. Raises NoFeasibleDesign when none holds."""
    s = found.settings
    limits = dict(s.constraints)
    fe, fe_choice = _verify(choice.alternatives, s.objects, s.forces, meta, s.aggregate, limits)
    ta, th = tolerance
    if fe_choice is None and (ta < CAUTIOUS_TOLERANCE[0] or th < CAUTIOUS_TOLERANCE[1]):
        # None of the top k holds under the FE: here the surrogate is bolder than the physics
        # (a collapse edge unlike those it learnt), so rank the same contenders with a margin.
        cautious = (max(ta, CAUTIOUS_TOLERANCE[0]), max(th, CAUTIOUS_TOLERANCE[1]))
        with torch.no_grad():
            safer, safer_order = _rank(net, found.cand, found.contenders, cautious, s)
        more, fe_choice = _verify(
            _alternatives(found.cand, safer, safer_order, top_k, resolution), s.objects, s.forces, meta, s.aggregate,
            limits,
        )  # fmt: skip
        fe = pd.concat([fe, more], ignore_index=True)
    if fe_choice is None:
        raise found.infeasible(fe)
    pick = {k: getattr(choice, k) for k in ("a", "h", "quality", "feasible_prob")}
    printed = np.round(found.cand.double().numpy() / resolution).astype(np.int64)
    at = np.round(np.array([fe_choice["a"], fe_choice["h"]]) / resolution).astype(np.int64)
    index = int(np.flatnonzero((printed == at).all(1))[0])
    return dataclasses.replace(
        _choice(net, found, index, resolution, top_k, choice.reasons, meta),
        latency_s=choice.latency_s,
        fe=fe,
        fe_choice=fe_choice,
        verified=True,
        surrogate_pick=pick,
    )


def _verify(
    alternatives: pd.DataFrame, objects, forces, meta: dict, aggregate: str, limits: dict | None = None
) -> tuple[pd.DataFrame, dict | None]:
    """FE results of the alternatives on every object, and the best of those that hold on all
    of them, within the constraints when given ({a, h, fe_quality}, or None when none does)."""
    material, geometry, grasp = physics(meta)
    limits = limits or {}
    margin = limits.get("margin", 1.0)
    rows, held = [], []  # held: (aggregate FE quality, a, h) of the designs that hold on every object
    for _, alt in alternatives.iterrows():
        qs, ok = [], True
        for (name, obj), F in zip(objects, forces):
            r = simulate_grasp(
                FinRayDesign(float(alt.a), float(alt.h)),
                obj,
                F,
                material=material,
                geometry=geometry,
                probe_force=margin * F if margin > 1 else None,
                **grasp,
            )
            rows.append(
                {
                    "a": alt.a,
                    "h": alt.h,
                    "object": name,
                    "force": F,
                    "status": r.status,
                    "reason": r.reason,
                    "fe_quality": r.quality,
                    "surrogate_quality": alt.quality,
                    "max_stress": r.max_stress,
                    "capacity": r.capacity,
                }
            )
            qs.append(r.quality)
            within = r.max_stress <= limits.get("max_stress", math.inf) and r.capacity >= margin * F * (1 - 1e-6)
            ok = ok and r.status == "ok" and (within or not limits)
        aggregated = min(qs) if aggregate == "min" else float(np.mean(qs))
        rows[-1]["aggregate_fe_quality"] = aggregated
        if ok:
            held.append((aggregated, float(alt.a), float(alt.h)))
    if not held:
        return pd.DataFrame(rows), None
    q, a, h = max(held, key=lambda d: d[0])  # the first of equals, as the ranking had them
    return pd.DataFrame(rows), {"a": a, "h": h, "fe_quality": q}

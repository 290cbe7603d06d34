"""pareto_designs: the trade-offs a designer weighs, as the non-dominated designs of the box.

Objectives (each predicted with its ensemble spread, and taken pessimistically: mean - risk * std
for those to raise, mean + risk * std for those to lower):
  quality  w_G, the wrap of the grasp (up)
  margin   capacity / F, the force margin before collapse (up); capacities above the force to
           which the data measured them (the capacity ceiling) count as the ceiling
  stress   max stress / yield strength of the material (down): the durability of a TPU part
  force    the closing force reached (up; F itself when the grasp holds)
Only designs with P(feasible) >= min_feasible on every object take part.

Method: a dense batched screen of the box (grid x grid designs in one pass of the ensemble, a few
milliseconds), snapped to the print resolution, then the non-dominated filter. The front of a
smooth 2-parameter design space is a curve or a patch: at 41 x 41 (0.03 mm in a, 0.65 mm in h) the
screen resolves it to well under the surrogate's own error, so no search refines it further.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from ._checks import whole_number
from .geometry import FinRayDesign
from .queries import MIN_FEASIBLE, design_box, grasp_forces, physics, resolve_objects
from .select import RESOLUTION, SEARCH_THREADS, capacity_ceiling, design_inputs, load_selector_model, torch_threads
from .simulate import simulate_grasp

__all__ = ["OBJECTIVES", "pareto_designs", "fe_objectives", "non_dominated", "hypervolume"]

# name -> (what it is, +1 to raise, -1 to lower)
OBJECTIVES = {
    "quality": ("w_G", 1),
    "margin": ("capacity / F", 1),
    "stress": ("max stress / yield strength", -1),
    "force": ("closing force reached, N", 1),
}
DEFAULT_OBJECTIVES = ("quality", "margin", "stress")


def non_dominated(values: np.ndarray) -> np.ndarray:
    """Mask (n,) of the rows of values (n, m), all to be raised, that no other row dominates (as
    good in every column and better in one). Duplicates are kept once (the first).

    Rows are visited best first in lexicographic order, so that only rows already kept can
    dominate the next one: each is compared with the front so far, not with all n."""
    v = np.asarray(values, dtype=float)
    order = np.lexsort(v.T[::-1] * -1.0)  # by the first column, best first, then the next ...
    keep = np.zeros(len(v), dtype=bool)
    front = np.empty((0, v.shape[1]))
    for i in order:
        row = v[i]
        if len(front) and np.any(np.all(front >= row, axis=1)):  # dominated by, or equal to, one kept
            continue
        keep[i] = True
        front = np.vstack([front, row])
    return keep


def hypervolume(values: np.ndarray, reference: np.ndarray) -> float:
    """The volume dominated by the rows of values (n, m), all to be raised, above `reference` (m,):
    exact, by slicing along the first column (m <= 3; n up to a few thousand)."""
    v = values[np.all(values > reference, axis=1)]
    if len(v) == 0:
        return 0.0
    if v.shape[1] == 1:
        return float(v[:, 0].max() - reference[0])
    v = v[np.argsort(-v[:, 0])]
    total = 0.0
    for i in range(len(v)):
        lower = v[i + 1, 0] if i + 1 < len(v) else reference[0]
        width = v[i, 0] - lower
        if width > 0:
            total += width * hypervolume(v[: i + 1, 1:], reference[1:])
    return total


def pareto_designs(
    object_params: Any,
    force: float,
    objectives: tuple[str, ...] = DEFAULT_OBJECTIVES,
    *,
    model: str | Path | None = None,
    verify: bool = False,
    risk: float = 1.0,
    min_feasible: float = MIN_FEASIBLE,
    grid: int = 41,
    design_space: dict | None = None,
    resolution: float = RESOLUTION,
    threads: int | None = SEARCH_THREADS,
) -> pd.DataFrame:
    """The non-dominated designs of the box on the surrogate, for an object (or a set) and a force.

    Args:
        object_params, force, model, design_space, risk, min_feasible, resolution, threads: as
            for predict_design (a set of objects counts each objective at its worst over the set).
        objectives: any subset of OBJECTIVES, at least one.
        verify: also run the FE on every front design (columns fe_status and fe_<objective>).
        grid: designs per axis of the screen.
    Returns:
        DataFrame, one row per front design, best quality first: a, h (mm), each objective and
        its ensemble spread (<name>_std), feasible_prob. Empty when no design is feasible.
    Raises:
        ValueError: an unknown objective, or bad input as predict_design raises it.
    """
    objectives = tuple(objectives)
    unknown = [o for o in objectives if o not in OBJECTIVES]
    if not objectives or unknown or len(set(objectives)) != len(objectives):
        raise ValueError(f"objectives = {objectives!r}: a subset of {list(OBJECTIVES)}, each once, at least one")
    if not (whole_number(grid) and grid >= 2):
        raise ValueError(f"grid = {grid!r}: must be an integer >= 2")
    objects = resolve_objects(object_params)
    forces = grasp_forces(force, len(objects))
    net, meta = load_selector_model(model)
    space = design_box(meta, design_space)
    yield_strength = float(meta["material"]["yield_strength"])
    ceiling = capacity_ceiling(meta)
    with torch_threads(threads), torch.no_grad():
        a = _printable(np.linspace(*space["a"], grid), resolution, space["a"])
        h = _printable(np.linspace(*space["h"], grid), resolution, space["h"])
        A, H = (torch.tensor(v.ravel(), dtype=torch.float32) for v in np.meshgrid(a, h, indexing="ij"))
        x = design_inputs(A, H, objects, forces)  # (n_obj, B, 6)
        scalars, (cap_mean, cap_spread) = net.search_heads(x.reshape(-1, 6))
        shape = (-1, x.shape[0], x.shape[1])  # (K, n_obj, B)
        pk = net.feasibility((cap_mean.reshape(shape), cap_spread.reshape(shape)), x[..., 2])
        members = {
            "quality": scalars[..., 0].reshape(shape),
            "margin": torch.exp(cap_mean.reshape(shape)).clamp(max=ceiling) / x[..., 2],
            "stress": scalars[..., 2].reshape(shape) / yield_strength,
            "force": scalars[..., 3].reshape(shape),
        }
        # Every reduction inside the block: on torch's default threads these small ops wait on
        # busy cores (tens of ms each), as the search's do.
        p = (pk.mean(0) - risk * _spread(pk)).clamp(0.0, 1.0).amin(0).numpy()
        table = {"a": np.repeat(a, len(h)), "h": np.tile(h, len(a))}  # as the grid's rows, exact decimals
        pessimistic = []
        for name in objectives:
            sign = OBJECTIVES[name][1]
            m, s = members[name].mean(0), _spread(members[name])
            worst = (m - sign * risk * s) * sign  # raised: the pessimistic value, signed to raise
            table[name] = (m.amin(0) if sign > 0 else m.amax(0)).numpy()
            table[f"{name}_std"] = s.amax(0).numpy()
            pessimistic.append(worst.amin(0).numpy())
    table["feasible_prob"] = p
    frame = pd.DataFrame(table)
    feasible = p >= min_feasible
    score = np.column_stack(pessimistic)[feasible]
    front = frame[feasible][non_dominated(score)].copy()
    front = front.sort_values(objectives[0], ascending=OBJECTIVES[objectives[0]][1] < 0).reset_index(drop=True)
    if verify and len(front):
        front = _verified(front, objects, forces, meta, objectives, ceiling)
    return front


def _spread(t: torch.Tensor) -> torch.Tensor:
    return t.std(0, unbiased=False) if t.shape[0] > 1 else torch.zeros_like(t[0])


def _printable(values: np.ndarray, resolution: float, bounds: tuple[float, float]) -> np.ndarray:
    """values snapped to the print grid inside bounds, each once."""
    lo = math.ceil(bounds[0] / resolution - 1e-9) * resolution
    hi = math.floor(bounds[1] / resolution + 1e-9) * resolution
    return np.unique(np.round(np.clip(np.round(values / resolution) * resolution, lo, hi), 9))


def fe_objectives(a: float, h: float, obj, force: float, meta: dict, ceiling: float) -> dict[str, Any]:
    """The FE's values of every objective for one design on one object at one force (the trace
    probes on to the capacity ceiling for the margin)."""
    material, geometry, grasp = physics(meta)
    r = simulate_grasp(
        FinRayDesign(a, h), obj, force, probe_force=ceiling, material=material, geometry=geometry, **grasp
    )
    return {
        "status": r.status,
        "quality": r.quality,
        "margin": min(r.capacity, ceiling) / force,
        "stress": r.max_stress / material.yield_strength,
        "force": r.contact_force,
    }


def _verified(front: pd.DataFrame, objects, forces, meta: dict, objectives, ceiling: float) -> pd.DataFrame:
    """front with the FE's values of each objective (worst over the objects) and its status."""
    rows = []
    for a, h in zip(front.a, front.h):
        per = [fe_objectives(float(a), float(h), o, F, meta, ceiling) for (_, o), F in zip(objects, forces)]
        row = {"fe_status": "ok" if all(r["status"] == "ok" for r in per) else "overshot"}
        if any(r["status"] == "failed" for r in per):
            row["fe_status"] = "failed"
        for name in objectives:
            values = [r[name] for r in per]
            row[f"fe_{name}"] = min(values) if OBJECTIVES[name][1] > 0 else max(values)
        rows.append(row)
    return pd.concat([front, pd.DataFrame(rows)], axis=1)

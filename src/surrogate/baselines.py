"""The selectors predict_design is measured against, with its call shape: `select_lookup` (the
paper's Eq. 4 and Algorithm 1 over a stored grid), `select_knn` (k nearest training rows) and
`select_fe` (FE brute force on a design grid, the truth), and `fe_quality_map` under the last."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pandas as pd

from ._pool import process_map
from .geometry import FingerGeometry, FinRayDesign
from .materials import Material
from .model import INPUTS
from .objects import Superquadric
from .queries import design_box, grasp_forces, physics, resolve_objects
from .simulate import simulate_forces, simulate_grasp

__all__ = ["select_lookup", "select_knn", "select_fe", "fe_quality_map", "fe_objective_maps"]


def select_lookup(
    object_params: Any,
    force: float,
    stored: pd.DataFrame,
    *,
    alpha: float = 1.0,
    beta: float = 1.0,
    sigma: float = math.inf,
) -> dict[str, Any]:
    """The paper's selector: the nearest stored (object, force) by Eq. 4, then Algorithm 1.

    Q = alpha |F_o - F| + beta sum_k (|a_k - a_k'| + |e_k - e_k'|) over the grasp-plane a1, a2 and
    e2 (e1 does not shape the grasp plane); Algorithm 1 is the linear arg max of the stored
    quality over the designs stored for that (object, force). Q >= sigma flags the object as unknown
    (the paper then simulates; here the nearest is still used, and `known` is False).
    """
    ((_, obj),) = resolve_objects(object_params)
    (F,) = grasp_forces(force, 1)
    keys = ["a1", "a2", "e2", "F"]
    groups = stored.groupby(keys, sort=False)
    best_q, best_key = math.inf, None
    for key, _ in groups:
        a1, a2, e2, F_o = key
        q = alpha * abs(F_o - F) + beta * (abs(a1 - obj.a1) + abs(a2 - obj.a2) + abs(e2 - obj.e2))
        if q < best_q:
            best_q, best_key = q, key
    rows = groups.get_group(best_key)
    top = rows.loc[rows.quality.idxmax()]  # Algorithm 1
    return {
        "a": float(top.a),
        "h": float(top.h),
        "Q": float(best_q),
        "known": bool(best_q < sigma),
        "stored_object": dict(zip(keys, best_key)),
    }


def select_knn(
    object_params: Any, force: float, train: pd.DataFrame, *, design_space: dict, k: int = 5, grid: int = 41
) -> dict[str, Any]:
    """k-nearest neighbours of the training rows predict w_G (0 when over-shot) on a design grid."""
    from sklearn.neighbors import KNeighborsRegressor
    from sklearn.preprocessing import StandardScaler

    ((_, obj),) = resolve_objects(object_params)
    (F,) = grasp_forces(force, 1)
    data = train[train.status != "failed"]
    scaler = StandardScaler().fit(data[list(INPUTS)].to_numpy(float))
    knn = KNeighborsRegressor(k, weights="distance").fit(
        scaler.transform(data[list(INPUTS)].to_numpy(float)), data.quality.to_numpy(float)
    )
    space = design_box({}, design_space)
    a, h = np.meshgrid(np.linspace(*space["a"], grid), np.linspace(*space["h"], grid), indexing="ij")
    x = np.column_stack(
        [
            a.ravel(),
            h.ravel(),
            np.full(a.size, F),
            np.full(a.size, obj.a1),
            np.full(a.size, obj.a2),
            np.full(a.size, obj.e2),
        ]
    )
    q = knn.predict(scaler.transform(x))
    i = int(np.argmax(q))
    return {"a": float(x[i, 0]), "h": float(x[i, 1]), "predicted_quality": float(q[i])}


def _fe_case(args: tuple) -> tuple[float, str]:
    a, h, obj, F, material, geometry, grasp = args
    r = simulate_grasp(FinRayDesign(a, h), obj, F, material=material, geometry=geometry, **grasp)
    return r.quality, r.status


def fe_quality_map(
    obj: Superquadric,
    force: float,
    a_values: np.ndarray,
    h_values: np.ndarray,
    *,
    material: Material,
    geometry: FingerGeometry,
    grasp: dict,
    n_jobs: int = 2,
    progress: bool = True,
) -> np.ndarray:
    """FE quality w_G (0 when over-shot or failed) on the grid a_values x h_values, in parallel."""
    jobs = [(float(a), float(h), obj, force, material, geometry, grasp) for a in a_values for h in h_values]
    bar = {"desc": "FE brute force", "unit": "case", "progress": progress}
    out = process_map(_fe_case, jobs, n_jobs=n_jobs, chunksize=16, **bar)
    return np.array([q for q, _ in out]).reshape(len(a_values), len(h_values))


def select_fe(
    object_params: Any, force: float, *, meta: dict, design_space: dict | None = None, grid: int = 41, n_jobs: int = 2
) -> dict[str, Any]:
    """FE brute force on a grid x grid design grid: the ground truth for regret."""
    ((_, obj),) = resolve_objects(object_params)
    (F,) = grasp_forces(force, 1)
    material, geometry, grasp = physics(meta)
    space = design_box(meta, design_space)
    a_values, h_values = np.linspace(*space["a"], grid), np.linspace(*space["h"], grid)
    start = time.perf_counter()
    q = fe_quality_map(obj, F, a_values, h_values, material=material, geometry=geometry, grasp=grasp, n_jobs=n_jobs)
    i, j = np.unravel_index(int(np.argmax(q)), q.shape)
    return {
        "a": float(a_values[i]),
        "h": float(h_values[j]),
        "fe_quality": float(q[i, j]),
        "map": q,
        "a_values": a_values,
        "h_values": h_values,
        "wall_time": time.perf_counter() - start,
    }


def _fe_trace(args: tuple) -> tuple[list[tuple[str, float, float]], float, bool]:
    a, h, obj, forces, probe, material, geometry, grasp = args
    rows = simulate_forces(
        FinRayDesign(a, h), obj, forces, probe_force=probe, material=material, geometry=geometry, **grasp
    )
    return [(r.status, r.quality, r.max_stress) for r in rows], float(rows[0].capacity), bool(rows[0].capacity_exact)


def fe_objective_maps(
    obj: Superquadric,
    forces: list[float],
    a_values: np.ndarray,
    h_values: np.ndarray,
    *,
    probe: float,
    material: Material,
    geometry: FingerGeometry,
    grasp: dict,
    n_jobs: int = 2,
    progress: bool = True,
) -> dict[str, np.ndarray]:
    """The FE on the grid a_values x h_values, one trace per design through `forces` (N, ascending)
    and on to `probe` N for the capacity: {"status" (na, nh, k) str, "quality" (na, nh, k) w_G,
    "max_stress" (na, nh, k) MPa, "capacity" (na, nh) N, "capacity_exact" (na, nh) bool}."""
    forces = sorted(float(f) for f in forces)
    jobs = [(float(a), float(h), obj, forces, probe, material, geometry, grasp) for a in a_values for h in h_values]
    bar = {"desc": "FE objectives", "unit": "trace", "progress": progress}
    out = process_map(_fe_trace, jobs, n_jobs=n_jobs, chunksize=8, **bar)
    shape = (len(a_values), len(h_values))
    return {
        "status": np.array([[s for s, _, _ in rows] for rows, _, _ in out]).reshape(*shape, len(forces)),
        "quality": np.array([[q for _, q, _ in rows] for rows, _, _ in out]).reshape(*shape, len(forces)),
        "max_stress": np.array([[m for _, _, m in rows] for rows, _, _ in out]).reshape(*shape, len(forces)),
        "capacity": np.array([c for _, c, _ in out]).reshape(shape),
        "capacity_exact": np.array([e for _, _, e in out]).reshape(shape),
        "forces": np.array(forces),
    }

"""What a design query is made of, checked: the objects, the forces, the design box, the physics
a model was trained on, and whether a query lies inside its training ranges."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ._checks import finite_number
from .geometry import FingerGeometry
from .materials import Material
from .objects import Superquadric, find_object

__all__ = [
    "resolve_objects",
    "fitted_object",
    "grasp_forces",
    "design_box",
    "out_of_range",
    "physics",
    "check_input_table",
    "POINT_FILES",
    "MIN_FEASIBLE",
]

POINT_FILES = (".npy", ".xyz", ".ply", ".stl", ".obj")  # accepted in place of object parameters

# The least P(feasible) of a choice. A choice sits where the search presses it, at this edge, so a
# calibrated model sees up to 1 - MIN_FEASIBLE of the choices whose optimum lies there collapse: on 141
# validation queries (python benchmarks/min_feasible.py) 0.95 took the collapses of the served model,
# its two other training seeds and tpu95a_active from 5 to 3 in 564 choices against 0.9, at +0.06% of
# median regret; the 3 left are one query where the capacity heads over-predict, which 0.97 keeps too.
MIN_FEASIBLE = 0.95


def resolve_objects(object_params: Any) -> list[tuple[str, Superquadric]]:
    """Named superquadrics from a name in the library, a dict, a Superquadric, a point or mesh
    file to fit, or a list of them."""
    items = list(object_params) if isinstance(object_params, (list, tuple)) else [object_params]
    if not items:
        raise ValueError("object_params = []: give at least one object")
    out = []
    for i, item in enumerate(items):
        if isinstance(item, Superquadric):
            out.append((f"object_{i}", item))
        elif isinstance(item, (str, Path)) and Path(item).suffix.lower() in POINT_FILES:
            out.append(fitted_object(item))
        elif isinstance(item, str):
            out.append(find_object(item))
        elif isinstance(item, dict):
            missing = {"a1", "a2", "e2"} - set(item)
            if missing:
                raise ValueError(f"object_params = {item}: missing {sorted(missing)} (a1, a2 mm; e2 in [0.02, 2])")
            out.append(
                (
                    str(item.get("name", f"object_{i}")),
                    Superquadric(item["a1"], item["a2"], item["e2"], e1=item.get("e1", 1.0), a3=item.get("a3")),
                )
            )
        else:
            raise ValueError(
                f"object_params = {item!r}: expected a library name, a dict (a1, a2, e2) or a Superquadric"
            )
    return out


def fitted_object(path: str | Path, grasp_axis: int | None = None) -> tuple[str, Superquadric]:
    """The grasp-plane superquadric fitted to a point or mesh file (`fitting.fit_file`; grasp_axis
    its height, None: z), named by the file's stem."""
    from .fitting import fit_file

    shape = fit_file(path, grasp_axis=grasp_axis).shape
    return Path(path).stem, Superquadric(shape.a1, shape.a2, shape.e2)


def grasp_forces(force: Any, n: int) -> list[float]:
    """One grasp force (N) per object: `force` for all, or one each; finite and > 0."""
    values = list(force) if isinstance(force, (list, tuple, np.ndarray)) else [force] * n
    if len(values) != n:
        raise ValueError(f"force has {len(values)} values for {n} objects: give one force or one per object")
    for f in values:
        if not finite_number(f) or f <= 0:
            raise ValueError(f"force = {f!r} N: grasp force must be a finite number > 0")
    return [float(f) for f in values]


def design_box(meta: dict, design_space: dict | None) -> dict[str, tuple[float, float]]:
    """The (a, h) box of a search, mm: `design_space` when given, else the model's training box."""
    space = design_space or meta.get("input_ranges", {}).get("design")
    if not space:
        raise ValueError("the model's metadata has no design box (input_ranges.design): pass design_space")
    out = {}
    for key in ("a", "h"):
        if key not in space:
            raise ValueError(f"design_space = {space}: needs ranges for a and h (mm)")
        lo, hi = (float(v) for v in space[key])
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
            raise ValueError(f"design_space[{key!r}] = [{lo}, {hi}]: need 0 < low < high")
        out[key] = (lo, hi)
    if out["a"][1] >= out["h"][0]:
        raise ValueError(
            f"design_space: a up to {out['a'][1]} mm reaches h from {out['h'][0]} mm; ribs must be thinner than "
            "their spacing"
        )
    return out


def out_of_range(meta: dict, objects: list[tuple[str, Superquadric]], forces: list[float]) -> list[str]:
    """Why a query lies outside the model's training ranges, one reason per value (empty: inside)."""
    ranges = meta.get("input_ranges", {})
    reasons = []
    for (name, obj), F in zip(objects, forces):
        for key, value in (("a1", obj.a1), ("a2", obj.a2), ("e2", obj.e2)):
            lo, hi = ranges.get("object", {}).get(key, (-math.inf, math.inf))
            if not lo <= value <= hi:
                reasons.append(f"{name}: {key} = {value:g} outside the training range [{lo:g}, {hi:g}]")
        lo, hi = ranges.get("force", (-math.inf, math.inf))
        if not lo <= F <= hi:
            reasons.append(f"{name}: force = {F:g} N outside the training range [{lo:g}, {hi:g}] N")
    return reasons


def physics(meta: dict) -> tuple[Material, FingerGeometry, dict]:
    """The material, geometry and simulate_grasp options a model's data was made with."""
    return Material(**meta["material"]), FingerGeometry(**meta["geometry"]), dict(meta.get("grasp", {}))


def check_input_table(frame: Any, columns: tuple[str, ...] = ("a", "h", "F", "a1", "a2", "e2")) -> None:
    """Refuse a table of surrogate inputs (a DataFrame with the columns a, h mm, F N, a1, a2 mm,
    e2) that the FE could not have made: a missing column, a value that is no finite number, a
    rib no thinner than its spacing, a force, size or exponent out of bounds. ValueError naming
    the first offending row, column and value."""
    import pandas as pd

    if not isinstance(frame, pd.DataFrame):
        raise ValueError(f"model input: a table (DataFrame) with columns {list(columns)}, got {type(frame).__name__}")
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise ValueError(f"model input: missing columns {missing} (need {list(columns)})")
    if len(frame) == 0:
        raise ValueError("model input: no rows")
    lo_e2 = 0.02  # objects.MIN_EXPONENT
    rules = {
        "a": (lambda v, row: v > 0, "> 0 mm"),
        "h": (lambda v, row: v > row["a"], "> a (ribs thinner than their spacing)"),
        "F": (lambda v, row: v > 0, "> 0 N"),
        "a1": (lambda v, row: v > 0, "> 0 mm"),
        "a2": (lambda v, row: v > 0, "> 0 mm"),
        "e2": (lambda v, row: lo_e2 <= v <= 2, f"in [{lo_e2}, 2]"),
    }
    for i, row in enumerate(frame[list(columns)].to_dict("records")):
        for key in columns:
            value = row[key]
            ok, allowed = rules[key]
            if not finite_number(value) or not ok(value, row):
                raise ValueError(f"model input row {i}: {key} = {value!r}: must be a finite number {allowed}")

"""predict_design: the finger to print for an object and a force, chosen on the surrogate.

A batched grid over the design space, then gradient refinement with autograd inside the bounds,
maximising w_G as mean - risk * std over the ensemble, subject to P(feasible) >= min_feasible
(a chance constraint on over-shooting), rounded to the printable resolution. When no design in the
box meets the constraint it raises NoFeasibleDesign instead of answering; with verify=True the
answer is the best design the FE confirms. The baselines it is measured against are in
surrogate.baselines. This module checks the query and runs the steps: the answer types are in
surrogate.answers, the objective in surrogate.objective, the search in surrogate.search and the
FE check in surrogate.verify.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._checks import finite_number, whole_number
from .answers import DesignChoice, NoFeasibleDesign, capacity_ceiling
from .objective import _objective as _objective  # re-exported: the tests scan the objective
from .objective import _Settings, design_inputs, torch_threads
from .objects import Superquadric
from .queries import MIN_FEASIBLE, design_box, grasp_forces, out_of_range, resolve_objects
from .search import _choice, _search
from .search import _printed as _printed  # re-exported: the tests check the print grid
from .selector_model import load_selector_model
from .verify import CAUTIOUS_TOLERANCE as CAUTIOUS_TOLERANCE  # the margin predict_design's docstring names
from .verify import _verified

__all__ = [
    "DesignChoice",
    "NoFeasibleDesign",
    "capacity_ceiling",
    "design_inputs",
    "torch_threads",
    "predict_design",
    "load_selector_model",
    "MIN_FEASIBLE",
    "resolve_objects",
]

RESOLUTION = 0.05  # mm, what a printer resolves
SEARCH_THREADS = 1  # torch threads of a search: its batches are small, and threads wait on busy cores
BAND_POINTS = 5  # forces a band is checked at, evenly from its low to its high end
STRESS_ERROR_PER_MAE = 1.25  # a normal error's standard deviation over its mean absolute value


def predict_design(
    object_params: Any,
    force: float | Sequence[float],
    *,
    model: str | Path | None = None,
    design_space: dict | None = None,
    risk: float = 1.0,
    min_feasible: float = MIN_FEASIBLE,
    verify: bool = False,
    top_k: int = 5,
    aggregate: str = "min",
    resolution: float = RESOLUTION,
    grid: int = 15,
    refine_steps: int = 8,
    tolerance: tuple[float, float] = (0.0, 0.0),
    threads: int | None = SEARCH_THREADS,
    constraints: dict[str, float] | None = None,
) -> DesignChoice:
    """The fin-ray design (a, h) to print for an object (or a set of objects) and a grasp force.

    Args:
        object_params: a library name or alias (surrogate/library/ycb.csv: "chips_can", "Pringles"),
            a dict (a1, a2, e2; e1, a3 optional), a Superquadric, a point-cloud file (.npy,
            .xyz, .ply) or a mesh (.stl, .obj) to fit (a 3D one's z = its height), or a list of them; a
            list picks the one finger that maximises the worst-case (aggregate="min") or mean
            quality over the set.
        force: grasp force, N: one for all, a list of one per object, or a tuple (low, high), a
            band the controller holds: the finger whose worst (aggregate="min") or mean quality
            over BAND_POINTS forces of the band is best, feasible up to its top (with a set of
            objects, over every object and force).
        model: a model folder or file, or an MLflow model URI (models:/finray-surrogate@champion);
            None: $SURROGATE_MODEL, else models/tpu95a (see surrogate.selector_model).
        design_space: {"a": [lo, hi], "h": [lo, hi]} mm; the model's training ranges when None.
        risk: weight of the ensemble std in mean - risk * std, of w_G (the score) and of
            P(feasible) (the constraint); 0 = risk neutral.
        min_feasible: smallest acceptable probability that F is within reach (not over-shot); the
            default, MIN_FEASIBLE, was chosen on validation queries (benchmarks/min_feasible.py).
        verify: run the FE on the top-k designs and answer with the best one that holds; when
            none does, the top k of the same search with a print-tolerance margin of at least
            CAUTIOUS_TOLERANCE (0.05 mm on a, 0.5 mm on h) are checked too.
        top_k: number of alternatives.
        resolution: printable resolution of a and h, mm.
        grid: grid points per axis of the first, batched search.
        refine_steps: at most this many local screens about the best grid points, each at half
            the spacing of the last, from one grid cell down to the print resolution.
        tolerance: (da, dh) mm, a print tolerance to hedge against: a design counts as feasible
            only if the designs at a +- da and h +- dh are too (the optimum hugs the collapse
            edge; the FE optimum it is measured against assumes an exact print, so 0 by default).
        threads: torch intra-op threads of the search (restored after); one is fastest for its
            small batches when other work keeps the cores busy. None: torch's own setting.
        constraints: {"max_stress": MPa, "margin": capacity / F >= this}, held as chance
            constraints with feasibility: feasible_prob is then P(feasible and every constraint),
            and with verify=True the FE must meet them too.
    Returns:
        DesignChoice. A query outside the training ranges warns and sets in_distribution=False.
    Raises:
        NoFeasibleDesign: no design in the box meets min_feasible on the surrogate, or with
            verify=True none of the designs checked holds under the FE.
        ValueError: bad input, naming the value and what is allowed.
    """
    ta, th = _checked(aggregate, risk, min_feasible, resolution, top_k, grid, refine_steps, threads, tolerance)
    objects, forces = _query(object_params, force)
    limits = _constraints(constraints)
    net, meta = load_selector_model(model)
    if "max_stress" in limits:
        limits["stress_error"] = STRESS_ERROR_PER_MAE * float(
            meta.get("metrics", {}).get("test/max_stress_mae_mpa", 0.0)
        )
    start = time.perf_counter()  # the answer's latency: the search, with the model loaded
    space = design_box(meta, design_space)
    ceiling = capacity_ceiling(meta)
    _within_reach(objects, forces, limits, ceiling)
    reasons = out_of_range(meta, objects, forces)
    if reasons:
        warnings.warn("query outside the surrogate's training ranges: " + "; ".join(reasons), UserWarning, stacklevel=2)
    settings = _Settings(objects, forces, risk, min_feasible, aggregate, tuple(sorted(limits.items())))
    with torch_threads(threads):
        found = _search(net, space, settings, grid, refine_steps, resolution, (ta, th), top_k)
        found.ceiling = ceiling
        if float(found.ranked["feasible"][found.order[0]]) < min_feasible:
            raise found.infeasible(None)
        choice = _choice(net, found, int(found.order[0]), resolution, top_k, reasons, meta)
        choice.latency_s = time.perf_counter() - start
        if verify:  # on the search's threads too: the cautious re-ranking and the answer's forward pass
            choice = _verified(choice, net, found, meta, (ta, th), resolution, top_k)
    return choice


def _checked(
    aggregate: str,
    risk: float,
    min_feasible: float,
    resolution: float,
    top_k: int,
    grid: int,
    refine_steps: int,
    threads: int | None,
    tolerance: tuple[float, float],
) -> tuple[float, float]:
    """The print tolerance (da, dh) mm, once every search argument is checked; ValueError naming
    the first that is not allowed."""
    if aggregate not in ("min", "mean"):
        raise ValueError(f"aggregate = {aggregate!r}: must be 'min' or 'mean'")
    for name, value, ok, allowed in (
        ("risk", risk, lambda v: v >= 0, ">= 0"),
        ("min_feasible", min_feasible, lambda v: 0 <= v < 1, "in [0, 1)"),
        ("resolution", resolution, lambda v: v > 0, "> 0 mm"),
    ):
        if not (finite_number(value) and ok(value)):
            raise ValueError(f"{name} = {value!r}: must be {allowed}")
    for name, value, least in (("top_k", top_k, 1), ("grid", grid, 2), ("refine_steps", refine_steps, 0)):
        if not (whole_number(value) and value >= least):
            raise ValueError(f"{name} = {value!r}: must be an integer >= {least}")
    if threads is not None and not (whole_number(threads) and threads >= 1):
        raise ValueError(f"threads = {threads!r}: must be an integer >= 1, or None for torch's own setting")
    try:
        ta, th = (float(v) for v in tolerance)
    except (TypeError, ValueError):
        raise ValueError(f"tolerance = {tolerance!r}: expected (da, dh) in mm") from None
    if not (math.isfinite(ta) and math.isfinite(th) and ta >= 0 and th >= 0):
        raise ValueError(f"tolerance = {tolerance!r}: da and dh must be finite and >= 0 mm")
    return ta, th


def _query(object_params: Any, force: Any) -> tuple[list[tuple[str, Superquadric]], list[float]]:
    """The named objects and one force (N) each; a band's objects each at every force of the band."""
    objects = resolve_objects(object_params)
    band = _band(force)
    if band is not None:  # every object at every force of the band
        points = np.linspace(*band, BAND_POINTS).tolist()
        objects = [named for named in objects for _ in points]
        forces = points * (len(objects) // len(points))
    else:
        forces = grasp_forces(force, len(objects))
    return objects, forces


def _within_reach(objects: list[tuple[str, Superquadric]], forces: list[float], limits: dict, ceiling: float) -> None:
    """Raise NoFeasibleDesign when the capacity the answer must be sure of (N, the top force with
    its margin) lies above the ceiling (N) up to which the model's data measured capacities."""
    needed = max(forces) * limits.get("margin", 1.0)
    if needed > ceiling:
        asked = f"{needed:g} N ({max(forces):g} N with the margin {limits['margin']:g})" if "margin" in limits else ""
        raise NoFeasibleDesign(
            f"its data measured the fingers' capacities only up to {ceiling:g} N, so it can vouch for no design "
            f"at {asked or f'{needed:g} N'} (`surrogate solve` simulates one)",
            [n for n, _ in objects],
            forces,
        )


def _band(force: Any) -> tuple[float, float] | None:
    """(low, high) N when force is a band (a tuple of two), else None."""
    if not isinstance(force, tuple):
        return None
    if len(force) != 2:
        raise ValueError(f"force = {force!r}: a band is a tuple (low, high) N; give one force per object as a list")
    lo, hi = grasp_forces(list(force), 2)
    if not lo < hi:
        raise ValueError(f"force = {force!r}: a band needs low < high N")
    return lo, hi


def _constraints(constraints: dict | None) -> dict[str, float]:
    """Checked constraints: max_stress (MPa, > 0) and margin (capacity / F, >= 1)."""
    if constraints is None:
        return {}
    if not isinstance(constraints, dict):
        raise ValueError(f"constraints = {constraints!r}: a dict such as {{'max_stress': 6.0, 'margin': 1.3}}")
    out = {}
    for key, value in constraints.items():
        if key == "max_stress" and finite_number(value) and value > 0:
            out[key] = float(value)
        elif key == "margin" and finite_number(value) and value >= 1:
            out[key] = float(value)
        else:
            raise ValueError(
                f"constraints[{key!r}] = {value!r}: allowed are max_stress (MPa, > 0) and margin (capacity / F, >= 1)"
            )
    return out

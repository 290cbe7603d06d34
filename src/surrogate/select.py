"""predict_design: the finger to print for an object and a force, chosen on the surrogate.

A batched grid over the design space, then gradient refinement with autograd inside the bounds,
maximising w_G as mean - risk * std over the ensemble, subject to P(feasible) >= min_feasible
(a chance constraint on over-shooting), rounded to the printable resolution. When no design in the
box meets the constraint it raises NoFeasibleDesign instead of answering; with verify=True the
answer is the best design the FE confirms. The baselines it is measured against are in
surrogate.baselines.
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from ._checks import finite_number, whole_number
from .geometry import FinRayDesign
from .model import INPUTS, Surrogate
from .objects import Superquadric
from .queries import design_box, grasp_forces, out_of_range, physics, resolve_objects
from .selector_model import load_selector_model
from .simulate import simulate_grasp

__all__ = [
    "DesignChoice",
    "NoFeasibleDesign",
    "capacity_ceiling",
    "design_inputs",
    "torch_threads",
    "predict_design",
    "load_selector_model",
    "resolve_objects",
]

RESOLUTION = 0.05  # mm, what a printer resolves
CAUTIOUS_TOLERANCE = (0.05, 0.5)  # mm on (a, h): the margin verify=True falls back to
SEARCH_THREADS = 1  # torch threads of a search: its batches are small, and threads wait on busy cores
BAND_POINTS = 5  # forces a band is checked at, evenly from its low to its high end
STRESS_ERROR_PER_MAE = 1.25  # a normal error's standard deviation over its mean absolute value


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


@contextmanager
def torch_threads(n: int | None) -> Iterator[None]:
    """torch's intra-op threads set to n inside the block (None: left as they are)."""
    was = torch.get_num_threads()
    if n is None or n == was:
        yield
        return
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(was)


def design_inputs(
    a: torch.Tensor, h: torch.Tensor, objects: list[tuple[str, Superquadric]], forces: list[float]
) -> torch.Tensor:
    """(n_objects, B, 6) inputs for designs (a, h) of shape (B,)."""
    rows = []
    for (_, o), F in zip(objects, forces):
        const = torch.tensor([F, o.a1, o.a2, o.e2], dtype=a.dtype).expand(a.shape[0], 4)
        rows.append(torch.cat([a[:, None], h[:, None], const[:, :1], const[:, 1:]], dim=1))
    return torch.stack(rows)


def _objective(
    net: Surrogate,
    a: torch.Tensor,
    h: torch.Tensor,
    objects,
    forces,
    risk: float,
    min_feasible: float,
    aggregate: str,
    dtype: torch.dtype = torch.float32,
    *,
    constraints: tuple[tuple[str, float], ...] = (),
) -> dict[str, torch.Tensor]:
    x = design_inputs(a, h, objects, forces)  # (n_obj, B, 6)
    flat = x.reshape(-1, 6)
    scalars, (cap_mean, cap_spread) = net.search_heads(flat, dtype)
    q = scalars[..., 0].reshape(-1, x.shape[0], x.shape[1])  # (K, n_obj, B) w_G
    limits = dict(constraints)
    # (K, n_obj, B): each member's P(margin x F < capacity): the target force within reach, with
    # the margin asked for (1: feasible, not over-shot)
    log_capacity = (cap_mean.reshape(q.shape), cap_spread.reshape(q.shape))
    pk = net.feasibility(log_capacity, x[..., 2] * limits.get("margin", 1.0))

    def spread(t: torch.Tensor) -> torch.Tensor:
        return t.std(0, unbiased=False) if t.shape[0] > 1 else torch.zeros_like(t[0])

    # Risk applies to feasibility too: the best designs sit at the edge of collapse, where a
    # confident-looking mean hides members that disagree.
    p = (pk.mean(0) - risk * spread(pk)).clamp(0.0, 1.0)
    if "max_stress" in limits:
        # P(max stress <= the limit), normal about the ensemble mean with the members' spread and
        # the model's measured test error in quadrature (the members alone agree too well).
        stress = scalars[..., 2].reshape(q.shape)
        sigma = torch.sqrt(spread(stress) ** 2 + limits.get("stress_error", 0.0) ** 2).clamp_min(1e-6)
        z = (limits["max_stress"] - stress.mean(0)) / sigma
        p = torch.minimum(p, 0.5 * (1.0 + torch.erf(z / math.sqrt(2.0))))
    q_mean, q_std = q.mean(0), spread(q)
    # Chance-constrained: the most w_G that holds with P(feasible) >= min_feasible. The expected
    # quality P * w_G instead trades w_G against P all the way up: with the capacity spreads
    # scaled out of fold it kept choices further from the edge than the FE optimum warrants
    # (on the validation queries, median regret 0.83% against 1.10% and 0.31% against 0.65%).
    score = q_mean - risk * q_std
    if aggregate == "min":
        agg, qa, qs = score.min(0).values, q_mean.min(0).values, q_std.max(0).values
    else:
        agg, qa, qs = score.mean(0), q_mean.mean(0), q_std.mean(0)
    p_min = p.min(0).values
    # The most force a design brings to bear on every object: for saying what no design reaches.
    capacity = torch.exp(cap_mean.reshape(q.shape).mean(0)).min(0).values
    return {
        "objective": _penalised(agg, p_min, min_feasible),
        "score": agg,
        "quality": qa,
        "quality_std": qs,
        "feasible": p_min,
        "capacity": capacity,
    }


def _penalised(score: torch.Tensor, feasible: torch.Tensor, min_feasible: float) -> torch.Tensor:
    """The objective: the score less a steep penalty where P(feasible) < min_feasible (the
    constraint as a penalty keeps the objective differentiable)."""
    return score - 10.0 * torch.relu(min_feasible - feasible)


@lru_cache(maxsize=8)
def _screening_dtype(net: Surrogate, batch: int, threads: int) -> torch.dtype:
    """bfloat16 for screening a batch of designs where this CPU runs it at least 1.5 times
    faster than float32 (one with bfloat16 matrix units, such as AMX), else float32. Timed once
    per model, batch size and thread count (threads: the caller's torch setting, a cache key)."""
    x = net.x_mean + net.x_std * torch.randn(batch, len(INPUTS), generator=torch.Generator().manual_seed(0))
    best = {}
    with torch.no_grad():
        for dtype in (torch.float32, torch.bfloat16):
            times = []
            for _ in range(7):
                start = time.perf_counter()
                net.search_heads(x, dtype)
                times.append(time.perf_counter() - start)
            best[dtype] = sorted(times)[1]  # the first calls warm up
    return torch.bfloat16 if best[torch.bfloat16] * 1.5 < best[torch.float32] else torch.float32


def predict_design(
    object_params: Any,
    force: float | Sequence[float],
    *,
    model: str | Path | None = None,
    design_space: dict | None = None,
    risk: float = 1.0,
    min_feasible: float = 0.9,
    verify: bool = False,
    top_k: int = 5,
    aggregate: str = "min",
    resolution: float = RESOLUTION,
    grid: int = 15,
    refine_steps: int = 4,
    tolerance: tuple[float, float] = (0.0, 0.0),
    threads: int | None = SEARCH_THREADS,
    constraints: dict[str, float] | None = None,
) -> DesignChoice:
    """The fin-ray design (a, h) to print for an object (or a set of objects) and a grasp force.

    Args:
        object_params: a library name or alias (data/objects/ycb.csv: "chips_can", "Pringles"),
            a dict (a1, a2, e2; e1, a3 optional), a Superquadric, a point-cloud file (.npy,
            .xyz, .ply) or a mesh (.stl, .obj; z = its height) to fit, or a list of them; a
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
        min_feasible: smallest acceptable probability that F is within reach (not over-shot).
        verify: run the FE on the top-k designs and answer with the best one that holds; when
            none does, the top k of the same search with a print-tolerance margin of at least
            CAUTIOUS_TOLERANCE (0.05 mm on a, 0.5 mm on h) are checked too.
        top_k: number of alternatives.
        resolution: printable resolution of a and h, mm.
        grid: grid points per axis of the first, batched search.
        refine_steps: gradient steps from the best grid points.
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
    objects = resolve_objects(object_params)
    band = _band(force)
    if band is not None:  # every object at every force of the band
        points = np.linspace(*band, BAND_POINTS).tolist()
        objects = [named for named in objects for _ in points]
        forces = points * (len(objects) // len(points))
    else:
        forces = grasp_forces(force, len(objects))
    limits = _constraints(constraints)
    net, meta = load_selector_model(model)
    if "max_stress" in limits:
        limits["stress_error"] = STRESS_ERROR_PER_MAE * float(
            meta.get("metrics", {}).get("test/max_stress_mae_mpa", 0.0)
        )
    start = time.perf_counter()  # the answer's latency: the search, with the model loaded
    space = design_box(meta, design_space)
    ceiling = capacity_ceiling(meta)
    needed = max(forces) * limits.get("margin", 1.0)  # the capacity the answer must be sure of, N
    if needed > ceiling:
        asked = f"{needed:g} N ({max(forces):g} N with the margin {limits['margin']:g})" if "margin" in limits else ""
        raise NoFeasibleDesign(
            f"its data measured the fingers' capacities only up to {ceiling:g} N, so it can vouch for no design "
            f"at {asked or f'{needed:g} N'} (`surrogate solve` simulates one)",
            [n for n, _ in objects],
            forces,
        )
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


@dataclass(frozen=True)
class _Settings:
    """What every evaluation of a query's objective shares."""

    objects: list[tuple[str, Superquadric]]
    forces: list[float]
    risk: float
    min_feasible: float
    aggregate: str

    constraints: tuple[tuple[str, float], ...] = ()

    def objective(self, net: Surrogate, a: torch.Tensor, h: torch.Tensor, dtype=torch.float32) -> dict:
        s = self
        return _objective(
            net, a, h, s.objects, s.forces, s.risk, s.min_feasible, s.aggregate, dtype, constraints=s.constraints
        )


@dataclass
class _Found:
    """A search's outcome: the contenders cand (n, 2) mm on the print grid, `_objective` at them,
    that under the print tolerance (`ranked`) and its order, best first; and the grid's most
    capable design (a, h) mm with its predicted capacity, N."""

    settings: _Settings
    cand: torch.Tensor
    contenders: dict[str, torch.Tensor]
    ranked: dict[str, torch.Tensor]
    order: torch.Tensor
    capable: tuple[float, float]
    capacity: float
    ceiling: float = math.inf  # N, the force up to which the model's data measured capacities

    def infeasible(self, fe: pd.DataFrame | None) -> NoFeasibleDesign:
        """The error for this search: nothing meets min_feasible, or (fe given) nothing the FE checked holds."""
        s, best = self.settings, float(self.ranked["feasible"].max())
        asked = [f"{k} {'>=' if k == 'margin' else '<='} {v:g}" for k, v in s.constraints if k != "stress_error"]
        held = f"P(feasible{', ' + ', '.join(asked) if asked else ''})"
        if fe is None:
            why = f"no design in the box reaches {held} >= {s.min_feasible:g} (the best: {best:.3f})"
        else:
            why = f"the FE confirms none of the {len(fe[['a', 'h']].drop_duplicates())} designs it checked"
        return NoFeasibleDesign(
            why,
            [n for n, _ in s.objects],
            s.forces,
            feasible_prob=best,
            capable=self.capable,
            capacity=self.capacity,
            fe=fe,
            ceiling=self.ceiling,
        )


def _search(
    net: Surrogate,
    space: dict,
    settings: _Settings,
    grid: int,
    refine_steps: int,
    resolution: float,
    tolerance: tuple[float, float],
    top_k: int,
) -> _Found:
    """Screen a grid x grid design grid, refine the best three by gradient steps, rank the
    printable designs around them (and the best grid points) under the print tolerance."""
    (a_lo, a_hi), (h_lo, h_hi) = space["a"], space["h"]
    with torch.no_grad():
        ga, gh = torch.meshgrid(torch.linspace(a_lo, a_hi, grid), torch.linspace(h_lo, h_hi, grid), indexing="ij")
        ga, gh = ga.reshape(-1), gh.reshape(-1)
        # The grid only screens: its best points are refined and all are ranked in float32.
        dtype = _screening_dtype(net, len(ga) * len(settings.objects), torch.get_num_threads())
        res = settings.objective(net, ga, gh, dtype)
    top_capacity = int(torch.argmax(res["capacity"]))
    capable = tuple(float(v) for v in _printed(torch.stack([ga[top_capacity], gh[top_capacity]]), resolution))
    starts = torch.topk(res["objective"], k=min(3, len(ga))).indices
    # Gradient refinement in unit coordinates, clamped to the box.
    u = (
        torch.stack([(ga[starts] - a_lo) / (a_hi - a_lo), (gh[starts] - h_lo) / (h_hi - h_lo)], dim=1)
        .clone()
        .requires_grad_(True)
    )
    opt = torch.optim.Adam([u], lr=0.04)
    for _ in range(refine_steps):
        opt.zero_grad()
        a = a_lo + u[:, 0] * (a_hi - a_lo)
        h = h_lo + u[:, 1] * (h_hi - h_lo)
        (-settings.objective(net, a, h)["objective"].sum()).backward()
        opt.step()
        with torch.no_grad():
            u.clamp_(0.0, 1.0)
    with torch.no_grad():
        a_ref = (a_lo + u[:, 0] * (a_hi - a_lo)).detach()
        h_ref = (h_lo + u[:, 1] * (h_hi - h_lo)).detach()

        # Candidates at the printable resolution: the corners around every refined point, and the
        # best grid points rounded (for the alternatives); all inside the box.
        def snap(v: torch.Tensor, lo: float, hi: float, up: bool) -> torch.Tensor:
            f = torch.ceil(v / resolution - 1e-9) if up else torch.floor(v / resolution + 1e-9)
            return torch.clamp(
                f * resolution,
                math.ceil(lo / resolution - 1e-9) * resolution,
                math.floor(hi / resolution + 1e-9) * resolution,
            )

        best_grid = torch.topk(res["objective"], k=min(max(24, top_k), len(ga))).indices
        ca = torch.cat(
            [snap(a_ref, a_lo, a_hi, up) for up in (False, True) for _ in (0, 1)]
            + [snap(ga[best_grid], a_lo, a_hi, False)]
        )
        ch = torch.cat(
            [snap(h_ref, h_lo, h_hi, up) for _ in (0, 1) for up in (False, True)]
            + [snap(gh[best_grid], h_lo, h_hi, False)]
        )
        cand = (
            torch.unique(torch.round(torch.stack([ca, ch], 1) / resolution).to(torch.int64), dim=0).to(torch.float32)
            * resolution
        )
        contenders = settings.objective(net, cand[:, 0], cand[:, 1])
        keep = torch.topk(contenders["objective"], k=min(24, len(cand))).indices
        cand = cand[keep]
        contenders = {k: v[keep] for k, v in contenders.items()}
        ranked, order = _rank(net, cand, contenders, tolerance, settings)
    return _Found(settings, cand, contenders, ranked, order, capable, float(res["capacity"][top_capacity]))


def _choice(
    net: Surrogate, found: _Found, best: int, resolution: float, top_k: int, reasons: list[str], meta: dict
) -> DesignChoice:
    """The DesignChoice of contender `best`, with the full forward pass (flank, stress, force) there."""
    s, r, cand = found.settings, found.ranked, found.cand
    a_best, h_best = (float(v) for v in _printed(cand[best], resolution))
    with torch.no_grad():
        x = design_inputs(cand[best : best + 1, 0], cand[best : best + 1, 1], s.objects, s.forces)
        full = net(x.reshape(-1, 6))
    flank = full.flank.numpy()
    return DesignChoice(
        a=a_best,
        h=h_best,
        quality=float(r["quality"][best]),
        quality_std=float(r["quality_std"][best]),
        feasible_prob=float(r["feasible"][best]),
        flank=flank[0] if len(s.objects) == 1 else flank,
        max_stress=float(full.max_stress.max()),
        contact_force=float(full.contact_force[0]),
        score=float(r["score"][best]),
        alternatives=_alternatives(cand, r, found.order, top_k, resolution),
        in_distribution=not reasons,
        reasons=reasons,
        objects=[n for n, _ in s.objects],
        forces=s.forces,
        model=str(meta.get("source", "")),
    )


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


def _rank(
    net: Surrogate,
    cand: torch.Tensor,
    contenders: dict[str, torch.Tensor],
    tolerance: tuple[float, float],
    settings: _Settings,
) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
    """The contenders' objective (and feasibility) under a print tolerance (da, dh) mm, and their
    order, best first. cand (n, 2) mm; contenders: `_objective` at cand, left unchanged."""
    ta, th = tolerance
    r = dict(contenders)
    if ta > 0 or th > 0:
        # A printed finger is only as good as its neighbours within the print tolerance: the best
        # designs sit at the edge of collapse, so feasibility must hold across them.
        stencil = torch.tensor([[0.0, 0.0], [-ta, 0.0], [ta, 0.0], [0.0, -th], [0.0, th]])
        pts = (cand[None, :, :] + stencil[:, None, :]).reshape(-1, 2)
        sp = settings.objective(net, pts[:, 0], pts[:, 1])["feasible"]
        r["feasible"] = sp.reshape(len(stencil), -1).min(0).values
        r["objective"] = _penalised(r["score"], r["feasible"], settings.min_feasible)
    return r, torch.argsort(r["objective"], descending=True)


def _printed(values: torch.Tensor, resolution: float) -> np.ndarray:
    """Designs on the print grid (mm) as exact decimals: 13.4, not float32's 13.400001."""
    return np.round(np.round(values.double().numpy() / resolution) * resolution, 9)


def _alternatives(
    cand: torch.Tensor, r: dict[str, torch.Tensor], order: torch.Tensor, top_k: int, resolution: float
) -> pd.DataFrame:
    """The top k ranked designs with what the surrogate predicts for them."""
    top = order[:top_k]
    return pd.DataFrame(
        {
            "a": _printed(cand[top, 0], resolution),
            "h": _printed(cand[top, 1], resolution),
            "quality": r["quality"][top].numpy(),
            "quality_std": r["quality_std"][top].numpy(),
            "feasible_prob": r["feasible"][top].numpy(),
            "score": r["score"][top].numpy(),
        }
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

"""predict_design: the finger to print for an object and a force, chosen on the surrogate.

A batched grid over the design space, then gradient refinement with autograd inside the bounds,
maximising w_G as mean - risk * std over the ensemble, subject to P(feasible) >= min_feasible
(a chance constraint on over-shooting), rounded to the printable resolution. The baselines share
the call shape: `select_lookup` (the paper's Eq. 4 and Algorithm 1 over a stored grid),
`select_knn` and `select_fe` (FE brute force, the truth).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from .geometry import FingerGeometry, FinRayDesign
from .materials import Material
from .model import INPUTS, Surrogate
from .objects import Superquadric, find_object
from .simulate import simulate_grasp
from .training import load_model

__all__ = [
    "DesignChoice",
    "predict_design",
    "resolve_objects",
    "load_selector_model",
    "select_lookup",
    "select_knn",
    "select_fe",
    "fe_quality_map",
]

DEFAULT_MODEL = Path("models") / "tpu95a"
RESOLUTION = 0.05  # mm, what a printer resolves
CAUTIOUS_TOLERANCE = (0.05, 0.5)  # mm on (a, h): the margin verify=True falls back to
POINT_FILES = (".npy", ".xyz", ".ply", ".stl", ".obj")  # accepted in place of object parameters


@dataclass
class DesignChoice:
    """The chosen design and what the surrogate predicts for it.

    a, h: mm; quality, quality_std: w_G if the grasp holds (mean, std over the ensemble; the
    aggregate over a set of objects); score: what the search maximises, w_G as mean - risk * std
    (the worst or the mean over a set), subject to feasible_prob >= min_feasible; feasible_prob:
    P(F < capacity), the force within the finger's reach, as mean - risk * std over the
    ensemble, the smallest over a set (and over the print-tolerance stencil when one is given);
    flank: (64, 2) mm, or (n_objects, 64, 2) for a set; max_stress MPa; contact_force N;
    alternatives: the top k designs; in_distribution with `reasons` when not; with verify=True,
    `fe` (FE results of the top k) and `fe_choice` (the best of them by FE).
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
    fe: pd.DataFrame | None = None
    fe_choice: dict[str, Any] | None = None
    latency_s: float = 0.0


# ---- inputs -----------------------------------------------------------------------------------
def resolve_objects(object_params: Any) -> list[tuple[str, Superquadric]]:
    """Named superquadrics from a name in the library, a dict, a Superquadric, or a list of them."""
    items = list(object_params) if isinstance(object_params, (list, tuple)) else [object_params]
    if not items:
        raise ValueError("object_params = []: give at least one object")
    out = []
    for i, item in enumerate(items):
        if isinstance(item, Superquadric):
            out.append((f"object_{i}", item))
        elif isinstance(item, (str, Path)) and Path(item).suffix.lower() in POINT_FILES:
            from .fitting import fit_superquadric, from_mesh, load_points

            is_mesh = Path(item).suffix.lower() in (".stl", ".obj")
            fit = from_mesh(item) if is_mesh else fit_superquadric(load_points(item))
            out.append((Path(item).stem, Superquadric(fit.shape.a1, fit.shape.a2, fit.shape.e2)))
        elif isinstance(item, str):
            out.append(find_object(item))
        elif isinstance(item, dict):
            missing = {"a1", "a2", "e2"} - set(item)
            if missing:
                raise ValueError(f"object_params = {item}: missing {sorted(missing)} (a1, a2 mm; e2 in (0, 2])")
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


def _forces(force: Any, n: int) -> list[float]:
    values = list(force) if isinstance(force, (list, tuple, np.ndarray)) else [force] * n
    if len(values) != n:
        raise ValueError(f"force has {len(values)} values for {n} objects: give one force or one per object")
    for f in values:
        if not isinstance(f, (int, float, np.floating, np.integer)) or not math.isfinite(f) or f <= 0:
            raise ValueError(f"force = {f!r} N: grasp force must be a finite number > 0")
    return [float(f) for f in values]


@lru_cache(maxsize=8)
def load_selector_model(model: str | None = None) -> tuple[Surrogate, dict]:
    """The surrogate from models/tpu95a, a folder or file, or an MLflow URI (models:/NAME/VERSION)."""
    if model is not None and str(model).startswith(("models:/", "runs:/")):
        import mlflow

        wrapped = mlflow.pyfunc.load_model(str(model)).unwrap_python_model()
        wrapped.net.requires_grad_(False)
        return wrapped.net, wrapped.meta
    net, meta = load_model(DEFAULT_MODEL if model is None else Path(model))
    net.requires_grad_(False)  # the search differentiates in the inputs only
    return net, meta


def _check_distribution(meta: dict, objects: list[tuple[str, Superquadric]], forces: list[float]) -> list[str]:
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


# ---- the search ---------------------------------------------------------------------------------
def _inputs(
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
) -> dict[str, torch.Tensor]:
    x = _inputs(a, h, objects, forces)  # (n_obj, B, 6)
    flat = x.reshape(-1, 6)
    scalars, (cap_mean, cap_spread) = net.search_heads(flat, dtype)
    q = scalars[..., 0].reshape(-1, x.shape[0], x.shape[1])  # (K, n_obj, B) w_G
    # (K, n_obj, B): each member's P(F < capacity), the target force within reach
    pk = net.feasibility((cap_mean.reshape(q.shape), cap_spread.reshape(q.shape)), x[..., 2])

    def spread(t: torch.Tensor) -> torch.Tensor:
        return t.std(0, unbiased=False) if t.shape[0] > 1 else torch.zeros_like(t[0])

    # Risk applies to feasibility too: the best designs sit at the edge of collapse, where a
    # confident-looking mean hides members that disagree.
    p = (pk.mean(0) - risk * spread(pk)).clamp(0.0, 1.0)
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
    return {
        "objective": _penalised(agg, p_min, min_feasible),
        "score": agg,
        "quality": qa,
        "quality_std": qs,
        "feasible": p_min,
    }


def _penalised(score: torch.Tensor, feasible: torch.Tensor, min_feasible: float) -> torch.Tensor:
    """The objective: the score less a steep penalty where P(feasible) < min_feasible (the
    constraint as a penalty keeps the objective differentiable)."""
    return score - 10.0 * torch.relu(min_feasible - feasible)


@lru_cache(maxsize=8)
def _screening_dtype(net: Surrogate, batch: int) -> torch.dtype:
    """bfloat16 for screening a batch of designs where this CPU runs it at least 1.5 times
    faster than float32 (one with bfloat16 matrix units, such as AMX), else float32. Timed once
    per model and batch size."""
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


def _space(meta: dict, design_space: dict | None) -> dict[str, tuple[float, float]]:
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
) -> DesignChoice:
    """The fin-ray design (a, h) to print for an object (or a set of objects) and a grasp force.

    Args:
        object_params: a library name or alias (data/objects/ycb.csv: "chips_can", "Pringles"),
            a dict (a1, a2, e2; e1, a3 optional), a Superquadric, a point-cloud file (.npy,
            .xyz, .ply) or a mesh (.stl, .obj; z = its height) to fit, or a list of them; a
            list picks the one finger that maximises the worst-case (aggregate="min") or mean
            quality over the set.
        force: grasp force, N (one for all, or one per object).
        model: models/tpu95a when None, a model folder or file, or an MLflow model URI.
        design_space: {"a": [lo, hi], "h": [lo, hi]} mm; the model's training ranges when None.
        risk: weight of the ensemble std in mean - risk * std, of w_G (the score) and of
            P(feasible) (the constraint); 0 = risk neutral.
        min_feasible: smallest acceptable probability that F is within reach (not over-shot).
        verify: also run the FE on the top-k designs and report the FE-verified choice; when
            none of them holds, the top k of the same search with a print-tolerance margin of
            at least CAUTIOUS_TOLERANCE (0.05 mm on a, 0.5 mm on h) are checked too.
        top_k: number of alternatives.
        resolution: printable resolution of a and h, mm.
        grid: grid points per axis of the first, batched search.
        refine_steps: gradient steps from the best grid points.
        tolerance: (da, dh) mm, a print tolerance to hedge against: a design counts as feasible
            only if the designs at a +- da and h +- dh are too (the optimum hugs the collapse
            edge; the FE optimum it is measured against assumes an exact print, so 0 by default).
    Returns:
        DesignChoice. A query outside the training ranges warns and sets in_distribution=False.
    """
    start = time.perf_counter()
    if aggregate not in ("min", "mean"):
        raise ValueError(f"aggregate = {aggregate!r}: must be 'min' or 'mean'")
    for name, value, ok, allowed in (
        ("risk", risk, lambda v: v >= 0, ">= 0"),
        ("min_feasible", min_feasible, lambda v: 0 <= v < 1, "in [0, 1)"),
        ("resolution", resolution, lambda v: v > 0, "> 0 mm"),
    ):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and ok(value)):
            raise ValueError(f"{name} = {value!r}: must be {allowed}")
    if not (isinstance(top_k, int) and top_k >= 1):
        raise ValueError(f"top_k = {top_k!r}: must be an integer >= 1")
    try:
        ta, th = (float(v) for v in tolerance)
    except (TypeError, ValueError):
        raise ValueError(f"tolerance = {tolerance!r}: expected (da, dh) in mm") from None
    if not (math.isfinite(ta) and math.isfinite(th) and ta >= 0 and th >= 0):
        raise ValueError(f"tolerance = {tolerance!r}: da and dh must be finite and >= 0 mm")
    objects = resolve_objects(object_params)
    forces = _forces(force, len(objects))
    net, meta = load_selector_model(None if model is None else str(model))
    space = _space(meta, design_space)
    reasons = _check_distribution(meta, objects, forces)
    if reasons:
        warnings.warn("query outside the surrogate's training ranges: " + "; ".join(reasons), UserWarning, stacklevel=2)

    (a_lo, a_hi), (h_lo, h_hi) = space["a"], space["h"]
    with torch.no_grad():
        ga, gh = torch.meshgrid(torch.linspace(a_lo, a_hi, grid), torch.linspace(h_lo, h_hi, grid), indexing="ij")
        ga, gh = ga.reshape(-1), gh.reshape(-1)
        # The grid only screens: its best points are refined and all are ranked in float32.
        res = _objective(
            net, ga, gh, objects, forces, risk, min_feasible, aggregate, _screening_dtype(net, len(ga) * len(objects))
        )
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
        (-_objective(net, a, h, objects, forces, risk, min_feasible, aggregate)["objective"].sum()).backward()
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
        settings = (objects, forces, risk, min_feasible, aggregate)
        contenders = _objective(net, cand[:, 0], cand[:, 1], *settings)
        keep = torch.topk(contenders["objective"], k=min(24, len(cand))).indices
        cand = cand[keep]
        contenders = {k: v[keep] for k, v in contenders.items()}
        r, order = _rank(net, cand, contenders, (ta, th), *settings)
        best = int(order[0])
        table = _alternatives(cand, r, order, top_k, resolution)
        a_best, h_best = (float(v) for v in _printed(cand[best], resolution))
        full = net(_inputs(cand[best : best + 1, 0], cand[best : best + 1, 1], objects, forces).reshape(-1, 6))
    flank = full.flank.numpy()
    choice = DesignChoice(
        a=a_best,
        h=h_best,
        quality=float(r["quality"][best]),
        quality_std=float(r["quality_std"][best]),
        feasible_prob=float(r["feasible"][best]),
        flank=flank[0] if len(objects) == 1 else flank,
        max_stress=float(full.max_stress.max()),
        contact_force=float(full.contact_force[0]),
        score=float(r["score"][best]),
        alternatives=table,
        in_distribution=not reasons,
        reasons=reasons,
        objects=[n for n, _ in objects],
        forces=forces,
    )
    choice.latency_s = time.perf_counter() - start
    if verify:
        choice.fe, choice.fe_choice = _verify(table, objects, forces, meta, aggregate)
        if choice.fe_choice is None and (ta < CAUTIOUS_TOLERANCE[0] or th < CAUTIOUS_TOLERANCE[1]):
            # None of the top k holds under the FE: here the surrogate is bolder than the physics
            # (a collapse edge unlike those it learnt), so rank the same contenders with a margin.
            cautious = (max(ta, CAUTIOUS_TOLERANCE[0]), max(th, CAUTIOUS_TOLERANCE[1]))
            with torch.no_grad():
                safer, safer_order = _rank(net, cand, contenders, cautious, *settings)
            fe, choice.fe_choice = _verify(
                _alternatives(cand, safer, safer_order, top_k, resolution), objects, forces, meta, aggregate
            )
            choice.fe = pd.concat([choice.fe, fe], ignore_index=True)
    return choice


def _rank(
    net: Surrogate,
    cand: torch.Tensor,
    contenders: dict[str, torch.Tensor],
    tolerance: tuple[float, float],
    objects,
    forces,
    risk: float,
    min_feasible: float,
    aggregate: str,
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
        sp = _objective(net, pts[:, 0], pts[:, 1], objects, forces, risk, min_feasible, aggregate)["feasible"]
        r["feasible"] = sp.reshape(len(stencil), -1).min(0).values
        r["objective"] = _penalised(r["score"], r["feasible"], min_feasible)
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


def _physics(meta: dict) -> tuple[Material, FingerGeometry, dict]:
    return Material(**meta["material"]), FingerGeometry(**meta["geometry"]), dict(meta.get("grasp", {}))


def _verify(
    alternatives: pd.DataFrame, objects, forces, meta: dict, aggregate: str
) -> tuple[pd.DataFrame, dict | None]:
    """FE results of the alternatives on every object, and the best of those that hold on all
    of them ({a, h, fe_quality}, or None when none does)."""
    material, geometry, grasp = _physics(meta)
    rows, held = [], []  # held: (aggregate FE quality, a, h) of the designs that hold on every object
    for _, alt in alternatives.iterrows():
        qs, ok = [], True
        for (name, obj), F in zip(objects, forces):
            r = simulate_grasp(
                FinRayDesign(float(alt.a), float(alt.h)), obj, F, material=material, geometry=geometry, **grasp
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
                }
            )
            qs.append(r.quality)
            ok = ok and r.status == "ok"
        aggregated = min(qs) if aggregate == "min" else float(np.mean(qs))
        rows[-1]["aggregate_fe_quality"] = aggregated
        if ok:
            held.append((aggregated, float(alt.a), float(alt.h)))
    if not held:
        return pd.DataFrame(rows), None
    q, a, h = max(held, key=lambda d: d[0])  # the first of equals, as the ranking had them
    return pd.DataFrame(rows), {"a": a, "h": h, "fe_quality": q}


# ---- baselines with the same call shape ----------------------------------------------------------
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
    (F,) = _forces(force, 1)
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
    (F,) = _forces(force, 1)
    data = train[train.status != "failed"]
    scaler = StandardScaler().fit(data[list(INPUTS)].to_numpy(float))
    knn = KNeighborsRegressor(k, weights="distance").fit(
        scaler.transform(data[list(INPUTS)].to_numpy(float)), data.quality.to_numpy(float)
    )
    space = _space({}, design_space)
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
    from tqdm.auto import tqdm

    jobs = [(float(a), float(h), obj, force, material, geometry, grasp) for a in a_values for h in h_values]
    bar = tqdm(total=len(jobs), unit="case", desc="FE brute force", disable=not progress, leave=False)
    if n_jobs == 1:
        out = []
        for j in jobs:
            out.append(_fe_case(j))
            bar.update()
    else:
        with ProcessPoolExecutor(n_jobs) as pool:
            out = []
            for r in pool.map(_fe_case, jobs, chunksize=16):
                out.append(r)
                bar.update()
    bar.close()
    return np.array([q for q, _ in out]).reshape(len(a_values), len(h_values))


def select_fe(
    object_params: Any, force: float, *, meta: dict, design_space: dict | None = None, grid: int = 41, n_jobs: int = 2
) -> dict[str, Any]:
    """FE brute force on a grid x grid design grid: the ground truth for regret."""
    ((_, obj),) = resolve_objects(object_params)
    (F,) = _forces(force, 1)
    material, geometry, grasp = _physics(meta)
    space = _space(meta, design_space)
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

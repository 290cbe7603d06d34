"""Which FE cases an active-learning round asks for: near each task's predicted optimum, on its
predicted feasibility edge where the ensemble disagrees, and some to explore, none near another.

A case is a (design, object): a, h mm; a1, a2 mm; e2; plus the shift in [0, 1) that places its
forces in the force range (`sampling.spread_forces`). Everything is deterministic in the seed.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd
import torch
from scipy.stats import qmc

from ._checks import finite_number, whole_number
from .model import Surrogate
from .objective import _Settings
from .objects import Superquadric
from .search import _refined

__all__ = ["Acquisition", "CASE_COLUMNS", "propose"]

CASE_COLUMNS = ("a", "h", "a1", "a2", "e2")  # the coordinates of a case, in this order


@dataclass(frozen=True)
class Acquisition:
    """How a round's batch is drawn (the `active` config group).

    decision, edge: shares of the batch near the tasks' predicted optima and on their predicted
    feasibility edges (the rest explores the box); tasks: (object, force) tasks drawn per case
    asked for by those two; grid: designs per axis the optimum and the edge are screened on;
    jitter: std of the normal step (in box units) taken from a predicted optimum, so that a round
    learns its neighbourhood and not one point; min_distance: the least distance (in box units,
    over the five coordinates) between a proposed case and any other case, proposed or run;
    risk, min_feasible: the search's (as `predict_design`'s); refine_steps: the local screens that
    refine a task's best grid design, as `predict_design`'s do, so that a decision case lies where
    the selector would answer; resolution: the spacing (mm) they stop at.
    """

    decision: float = 0.6
    edge: float = 0.2
    tasks: int = 2
    grid: int = 15
    jitter: float = 0.03
    min_distance: float = 0.03
    risk: float = 1.0
    min_feasible: float = 0.9
    refine_steps: int = 8
    resolution: float = 0.05

    @classmethod
    def from_config(cls, c: dict) -> Acquisition:
        """Check the group's values, naming the first bad one."""
        a = cls(**{k: c[k] for k in cls.__dataclass_fields__ if k in c})
        for key in ("decision", "edge", "jitter", "min_distance", "min_feasible"):
            v = getattr(a, key)
            if not (finite_number(v) and 0 <= v <= 1):
                raise ValueError(f"active.acquisition.{key} = {v!r}: must be a number in [0, 1]")
        if a.decision + a.edge > 1:
            raise ValueError(f"active.acquisition: decision + edge = {a.decision + a.edge:g}: must be at most 1")
        for key in ("tasks", "grid"):
            v = getattr(a, key)
            if not (whole_number(v) and v >= 2):
                raise ValueError(f"active.acquisition.{key} = {v!r}: must be an integer >= 2")
        if not (whole_number(a.refine_steps) and a.refine_steps >= 0):
            raise ValueError(f"active.acquisition.refine_steps = {a.refine_steps!r}: must be an integer >= 0")
        if not (finite_number(a.resolution) and a.resolution > 0):
            raise ValueError(f"active.acquisition.resolution = {a.resolution!r}: must be a number > 0 mm")
        return a


def _box(meta: dict) -> tuple[np.ndarray, np.ndarray, tuple[float, float]]:
    r = meta["input_ranges"]
    lo = np.array([r["design"]["a"][0], r["design"]["h"][0], *(r["object"][k][0] for k in ("a1", "a2", "e2"))])
    hi = np.array([r["design"]["a"][1], r["design"]["h"][1], *(r["object"][k][1] for k in ("a1", "a2", "e2"))])
    return lo, hi, (float(r["force"][0]), float(r["force"][1]))


def _sobol(d: int, n: int, seed: int) -> np.ndarray:
    with warnings.catch_warnings():  # balance is best at powers of 2, but any n is valid
        warnings.simplefilter("ignore", UserWarning)
        return qmc.Sobol(d=d, scramble=True, seed=seed).random(n)


@torch.no_grad()
def _screen(net: Surrogate, tasks: np.ndarray, lo: np.ndarray, hi: np.ndarray, acq: Acquisition) -> dict:
    """Each task's predicted optimum and feasibility-edge design on a grid over (a, h).

    tasks: (T, 4) a1, a2 mm, e2, F N. The optimum is the grid design of highest `predict_design`
    objective (w_G as mean - risk x std, P(feasible) >= min_feasible as its penalty), refined by
    acq.refine_steps local screens as the search refines it; the edge, the grid design where the
    members' P(feasible) disagree most, weighted towards a mean P(feasible) of 1/2.
    Returns "optimum" and "edge" (T, 2) a, h mm, and "disagreement" (T,) at the edge design."""
    g = acq.grid
    a, h = np.meshgrid(np.linspace(lo[0], hi[0], g), np.linspace(lo[1], hi[1], g), indexing="ij")
    designs = np.stack([a.ravel(), h.ravel()], 1)  # (G, 2), G = g * g
    ta, th = torch.tensor(designs[:, 0], dtype=torch.float32), torch.tensor(designs[:, 1], dtype=torch.float32)
    space = {"a": (float(lo[0]), float(hi[0])), "h": (float(lo[1]), float(hi[1]))}
    cell = ((hi[0] - lo[0]) / (g - 1), (hi[1] - lo[1]) / (g - 1))
    optimum = np.empty((len(tasks), 2))
    for i, (a1, a2, e2, F) in enumerate(tasks):
        settings = _Settings(
            [("task", Superquadric(float(a1), float(a2), float(e2)))], [float(F)], acq.risk, acq.min_feasible, "min"
        )
        with torch.no_grad():
            best = int(settings.objective(net, ta, th)["objective"].argmax())
        start = (ta[best : best + 1], th[best : best + 1])
        ra, rh = _refined(net, space, settings, start, cell, acq.refine_steps, acq.resolution, (0.0, 0.0))
        optimum[i] = float(ra[0]), float(rh[0])
    T, G = len(tasks), len(designs)
    x = np.concatenate([np.repeat(designs[None], T, 0), np.repeat(tasks[:, None, [3, 0, 1, 2]], G, 1)], 2)
    flat = torch.tensor(x.reshape(-1, 6), dtype=torch.float32)  # a, h, F, a1, a2, e2
    K = len(net.members)
    pk = net.feasibility(tuple(t.reshape(K, T, G) for t in net.log_capacity(flat)), flat[:, 2].reshape(T, G))
    spread_p = pk.std(0, unbiased=False) if K > 1 else torch.zeros_like(pk[0])
    edge_score = spread_p * (1 - 2 * (pk.mean(0) - 0.5).abs())
    edge = edge_score.argmax(1).numpy()
    return {"optimum": optimum, "edge": designs[edge], "disagreement": edge_score[np.arange(T), edge].numpy()}


def _greedy(candidates: np.ndarray, taken: list[np.ndarray], n: int, min_distance: float) -> list[int]:
    """Indices of up to n candidates (box units, in order of preference) each at least
    min_distance from every case taken so far (which grows with them)."""
    chosen: list[int] = []
    pool = np.concatenate(taken) if taken else np.empty((0, candidates.shape[1]))
    for i, c in enumerate(candidates):
        if len(chosen) == n:
            break
        if len(pool) and np.min(np.linalg.norm(pool - c, axis=1)) < min_distance:
            continue
        chosen.append(i)
        pool = np.vstack([pool, c[None]])
    return chosen


def propose(
    net: Surrogate,
    meta: dict,
    n: int,
    existing: np.ndarray,
    seed: int,
    acq: Acquisition,
    trainable: Callable[[np.ndarray], np.ndarray] | None = None,
) -> pd.DataFrame:
    """n new cases for the FE: columns a, h, a1, a2, e2 (mm, mm, mm, mm, -), shift, task_F, source.

    net: the ensemble trained on the cases so far (eval mode); meta: its metadata (the box it
    covers); existing: (M, 5) the cases already run, in CASE_COLUMNS order; seed: this round's.
    task_F is the force N of the task a decision or edge case was found for (NaN: explore).
    source says why each was asked for: "decision" (near a task's predicted optimum), "edge" (its
    feasibility edge, where the members disagree most) or "explore" (a Sobol point of the box).
    trainable: objects (k, 3) a1, a2, e2 -> (k,) bool, those whose rows training will see (the
    others fall in held-out cells: their FE would only test); None keeps every object.
    """
    lo, hi, force = _box(meta)
    unit = lambda x: (x - lo) / (hi - lo)  # noqa: E731 - box units, the distance of min_distance
    rng = np.random.default_rng(seed)
    n_decision, n_edge = round(n * acq.decision), round(n * acq.edge)
    n_tasks = acq.tasks * max(n_decision, n_edge, 1)
    t = _sobol(4, 2 * n_tasks, seed)
    tasks = np.column_stack([lo[2:] + t[:, :3] * (hi[2:] - lo[2:]), force[0] + t[:, 3] * (force[1] - force[0])])
    keep = np.ones(len(tasks), bool) if trainable is None else trainable(tasks[:, :3])
    tasks = tasks[keep][:n_tasks]
    n_tasks = len(tasks)
    found = _screen(net, tasks, lo, hi, acq)
    step = rng.normal(0.0, acq.jitter, (n_tasks, 2)) * (hi[:2] - lo[:2])
    near_optimum = np.column_stack([np.clip(found["optimum"] + step, lo[:2], hi[:2]), tasks])
    order = np.argsort(-found["disagreement"], kind="stable")
    on_edge = np.column_stack([found["edge"], tasks])[order]
    explore = np.column_stack([lo + _sobol(5, 4 * n, seed + 1) * (hi - lo), np.full(4 * n, np.nan)])
    if trainable is not None:
        explore = explore[trainable(explore[:, 2:5])]
    taken = [unit(np.asarray(existing, dtype=float).reshape(-1, 5))]
    parts = []
    for source, cases, want in (
        ("decision", near_optimum, n_decision),
        ("edge", on_edge, n_edge),
        ("explore", explore, n - n_decision - n_edge),
    ):
        pick = _greedy(unit(cases[:, :5]), taken, want, acq.min_distance)
        taken.append(unit(cases[pick, :5]))
        chosen = pd.DataFrame(cases[pick, :5], columns=list(CASE_COLUMNS)).assign(task_F=cases[pick, 5])
        parts.append(chosen.assign(source=source))
    out = pd.concat(parts, ignore_index=True)
    short = n - len(out)
    if short > 0:  # too many near-duplicates: fill from more of the box
        extra = lo + _sobol(5, 16 * n, seed + 2) * (hi - lo)
        extra = extra if trainable is None else extra[trainable(extra[:, 2:])]
        pick = _greedy(unit(extra), taken, short, acq.min_distance)
        more = pd.DataFrame(extra[pick], columns=list(CASE_COLUMNS)).assign(task_F=np.nan, source="explore")
        out = pd.concat([out, more])
    out = out.reset_index(drop=True)
    out.insert(5, "shift", rng.random(len(out)))
    return out

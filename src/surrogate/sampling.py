"""The sampling plans of a dataset: which designs, objects and forces its rows are (sobol, lhs, grid, cases)."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
from scipy.stats import qmc

from .generate_settings import Settings

__all__ = ["plan_samples", "spread_forces", "top_force", "probe_ceiling"]


def plan_samples(s: Settings) -> pd.DataFrame:
    """The rows of a plan: sample_id (0..n-1), case_id, a, h, F, a1, a2, e2, object.

    A case is a (design, object); its rows are its forces. For sobol and lhs the cases fill the
    box (a, h and, unless objects are named, a1, a2, e2) and one more coordinate u of the same
    plan scrambles each case's forces: F_j = low + (high - low) frac(u + j / K), j = 0..K-1, an
    evenly spread set shifted per case, so that no two cases share a force grid. For grid, the
    cases are every (object, a, h) of the axes and their forces the grid's F axis. For cases, the
    cases are the given ones (an active-learning round's), each with its own force shift u.
    """
    if s.plan == "grid":
        forces = np.array(s.grid["F"])
        cases = [
            (a, h, o["a1"], o["a2"], o["e2"], o["name"])
            for o in s.objects
            for a in s.grid["a"]
            for h in s.grid["h"]
            if a < h
        ]
        table = pd.DataFrame(cases, columns=["a", "h", "a1", "a2", "e2", "object"])
        F = np.tile(forces, len(table))
    elif s.plan == "cases":
        x = np.array(s.cases, dtype=float)  # (n, 6): a, h, a1, a2, e2, shift
        table = pd.DataFrame(x[:, :5], columns=["a", "h", "a1", "a2", "e2"])
        table["object"] = ""
        F = spread_forces(x[:, 5], s.forces_per_case, s.force).reshape(-1)
    else:
        ranges = [s.a, s.h] + ([] if s.objects else [s.a1, s.a2, s.e2]) + [(0.0, 1.0)]
        lo, hi = np.array([r[0] for r in ranges]), np.array([r[1] for r in ranges])
        if s.plan == "sobol":
            with warnings.catch_warnings():  # balance is best at powers of 2, but any n is valid
                warnings.simplefilter("ignore", UserWarning)
                unit = qmc.Sobol(d=len(ranges), scramble=True, seed=s.seed).random(s.n_cases)
        else:
            unit = qmc.LatinHypercube(d=len(ranges), seed=s.seed).random(s.n_cases)
        x = lo + unit * (hi - lo)
        table = pd.DataFrame(x[:, :2], columns=["a", "h"])
        if s.objects:
            pick = [s.objects[i % len(s.objects)] for i in range(s.n_cases)]
            for k in ("a1", "a2", "e2"):
                table[k] = [float(o[k]) for o in pick]
            table["object"] = [str(o["name"]) for o in pick]
        else:
            table["a1"], table["a2"], table["e2"] = x[:, 2], x[:, 3], x[:, 4]
            table["object"] = ""
        F = spread_forces(x[:, -1], s.forces_per_case, s.force).reshape(-1)
    per_case = len(F) // max(len(table), 1)
    df = table.loc[table.index.repeat(per_case)].reset_index(drop=True)
    df.insert(2, "F", F)
    df.insert(0, "case_id", np.repeat(np.arange(len(table), dtype=np.int64), per_case))
    df.insert(0, "sample_id", np.arange(len(df), dtype=np.int64))
    return df


def spread_forces(shift: np.ndarray, k: int, force: tuple[float, float]) -> np.ndarray:
    """k forces per case, N, (cases, k): low + (high - low) frac(shift + j / k), j = 0..k-1, one in
    each of k equal strata of the range [low, high], placed by each case's shift in [0, 1)."""
    fraction = np.mod(np.asarray(shift, dtype=float).reshape(-1, 1) + np.arange(k) / k, 1.0)
    return force[0] + fraction * (force[1] - force[0])


def top_force(s: Settings) -> float:
    """The largest target force of the plan, N."""
    return max(s.grid["F"]) if s.plan == "grid" else s.force[1]


def probe_ceiling(s: Settings) -> float | None:
    """The force every trace closes up to for the capacity, N: the top of the force range times
    the probe factor; None when the probe is off (probe = 1)."""
    return s.probe * top_force(s) if s.probe > 1 else None

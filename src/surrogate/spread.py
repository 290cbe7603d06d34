"""The capacity spread scale: one factor on the ensemble members' spreads that makes them match
the errors on rows the heads never saw (`spread_scale`)."""

from __future__ import annotations

import math

import torch

__all__ = ["MIN_CALIBRATION_ROWS", "spread_scale"]

MIN_CALIBRATION_ROWS = 5  # measured capacities below which a spread scale means nothing


def spread_scale(mean: torch.Tensor, spread: torch.Tensor, truth: torch.Tensor) -> float:
    """The factor s on the members' own spreads that makes the errors of the ensemble mean, over
    their predicted spread (the members' disagreement and their own spreads times s), have unit
    mean square. mean, spread: (K, N) per-member log capacity and spread; truth: (N,) log N.
    NaN for fewer than MIN_CALIBRATION_ROWS rows: too few to say."""
    if len(truth) < MIN_CALIBRATION_ROWS:
        return math.nan
    r2 = (mean.mean(0) - truth) ** 2
    between = mean.var(0, unbiased=False) if mean.shape[0] > 1 else torch.zeros_like(r2)
    own = (spread**2).mean(0)
    lo, hi = 0.05, 20.0  # mean(r2 / (between + s^2 own)) falls as s grows: bisect for 1
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if float((r2 / (between + mid**2 * own)).mean()) > 1.0 else (lo, mid)
    return math.sqrt(lo * hi)

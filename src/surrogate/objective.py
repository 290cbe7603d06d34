"""The objective a design search maximises: w_G as mean - risk * std over the ensemble, with
P(feasible) and the constraints as a penalty; and the torch settings it runs under."""

from __future__ import annotations

import math
import platform
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache

import torch

from .model import INPUTS, Surrogate
from .objects import Superquadric

__all__ = ["design_inputs", "torch_threads"]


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


def _bfloat16_in_hardware() -> bool:
    """Whether this CPU may run bfloat16 faster than float32: not an x86 one without AVX512-BF16
    and AMX (by torch's own checks), where bfloat16 is emulated. True where it cannot say."""
    checks = [getattr(torch.cpu, name, None) for name in ("_is_avx512_bf16_supported", "_is_amx_tile_supported")]
    if platform.machine().lower() not in ("x86_64", "amd64") or None in checks:
        return True  # the timing decides
    return any(check() for check in checks)


@lru_cache(maxsize=8)
def _screening_dtype(net: Surrogate, batch: int, threads: int) -> torch.dtype:
    """bfloat16 for screening a batch of designs where this CPU runs it at least 1.5 times
    faster than float32 (one with bfloat16 matrix units, such as AMX), else float32. Timed once
    per model, batch size and thread count (threads: the caller's torch setting, a cache key),
    where the hardware may have bfloat16 units: on an x86 CPU without them the 14 timed calls took
    4 s of a process's first query, for float32 every time."""
    if not _bfloat16_in_hardware():
        return torch.float32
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

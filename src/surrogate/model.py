"""The surrogate: a deep ensemble of the plain networks (surrogate.networks) with its scalers, in physical units.

Inputs (B, 6): a (mm), h (mm), F (N), a1 (mm), a2 (mm), e2, normalised inside the model. Outputs:
the deformed front flank (B, 64, 2) mm as a displacement from the straight flank, the quality
head: w_G of a feasible grasp, an over-shot logit, the max stress (MPa) and the closing force
reached (N), and the capacity head: the log of the largest closing force the finger can bring to
bear on the object (its limit point, or the force at the stroke limit), which does not depend on
the target force F and so does not take it as an input: a log-normal with its own spread, learned
as a censored (Tobit) likelihood, since a case that reached F only bounds the capacity from below.
P(feasible) = P(F < capacity) comes from it: a margin in force, where the best designs sit (at
the edge of collapse), that is wide where collapse is erratic and narrow where it is regular.
A deep ensemble of K members gives a predictive standard deviation for each output.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass

import torch
from torch import nn

from .networks import (
    CAPACITY_COLUMNS,
    CAPACITY_INPUTS,
    INPUTS,
    SCALARS,
    HeadStacks,
    Member,
    linear_layers,
    run_stacked,
    stack_layers,
)
from .networks import FlankField as FlankField
from .networks import FlankMLP as FlankMLP
from .spread import MIN_CALIBRATION_ROWS as MIN_CALIBRATION_ROWS
from .spread import spread_scale
from .targets import TrainingData

__all__ = [
    "INPUTS",
    "SCALARS",
    "CAPACITY_INPUTS",
    "CAPACITY_COLUMNS",
    "Surrogate",
    "Prediction",
    "linear_layers",
    "stack_layers",
    "run_stacked",
    "spread_scale",
]


@dataclass
class Prediction:
    """Ensemble mean and standard deviation, in physical units.

    flank: (B, S, 2) mm, finger frame; quality: (B,) w_G if feasible; feasible: (B,) probability
    that the target force is reachable, P(F < capacity); max_stress: (B,) MPa; contact_force: (B,)
    N; capacity: (B,) N, the median largest closing force on the object (its std is relative:
    of the log, the members' own spread and their disagreement); overshot: (B,) probability of
    over-shooting from the over-shot logit; *_std alike.
    """

    flank: torch.Tensor
    flank_std: torch.Tensor
    quality: torch.Tensor
    quality_std: torch.Tensor
    feasible: torch.Tensor
    feasible_std: torch.Tensor
    max_stress: torch.Tensor
    max_stress_std: torch.Tensor
    contact_force: torch.Tensor
    contact_force_std: torch.Tensor
    capacity: torch.Tensor
    capacity_std: torch.Tensor
    overshot: torch.Tensor


class Surrogate(nn.Module):
    """A deep ensemble with its input and output scalers (buffers, saved with the weights).

    Args:
        kind: "mlp" or "neural_field" (the deformation head).
        width, depth: hidden layer width and count of every head.
        head_width: the quality head's width instead (None: width).
        capacity_width: the capacity head's width (None: head_width).
        ensemble: number of members K >= 1.
        n_stations: flank stations; finger_length: L, mm (the straight flank is y = s L).
        n_frequencies: Fourier features of s (neural_field only).
    """

    def __init__(
        self,
        kind: str = "mlp",
        width: int = 256,
        depth: int = 3,
        ensemble: int = 5,
        n_stations: int = 64,
        finger_length: float = 100.0,
        n_frequencies: int = 6,
        head_width: int | None = None,
        capacity_width: int | None = None,
    ) -> None:
        super().__init__()
        if ensemble < 1:
            raise ValueError(f"model.ensemble = {ensemble}: need at least one member")
        for name, value, instead in (
            ("head_width", head_width, "width"),
            ("capacity_width", capacity_width, "head_width"),
        ):
            if value is not None and not (isinstance(value, int) and value >= 1):
                raise ValueError(f"model.{name} = {value!r}: a whole number of units >= 1, or null for {instead}")
        # what a saved model is rebuilt from (model_files)
        self.config = {k: v for k, v in locals().items() if k in inspect.signature(Surrogate).parameters}
        self.members = nn.ModuleList(
            Member(kind, width, depth, n_stations, n_frequencies, head_width, capacity_width) for _ in range(ensemble)
        )
        s = torch.linspace(0.0, 1.0, n_stations)
        self.register_buffer("straight", torch.stack([torch.zeros_like(s), s * finger_length], dim=1))
        for name, size in (("x", len(INPUTS)), ("d", 2), ("s", len(SCALARS))):  # inputs, flank, quality head
            self.register_buffer(f"{name}_mean", torch.zeros(size))
            self.register_buffer(f"{name}_std", torch.ones(size))
        self.register_buffer("c_mean", torch.zeros(1))  # scaler of the log capacity
        self.register_buffer("c_std", torch.ones(1))
        # A factor on the predicted spread of the log capacity, calibrated on objects the heads
        # never saw after training (`surrogate.calibration`, or `calibrate_capacity`).
        self.register_buffer("capacity_scale", torch.ones(1))

    def fit_scalers(
        self,
        x: torch.Tensor,
        disp: torch.Tensor,
        scalars: torch.Tensor,
        masks: torch.Tensor,
        capacity: torch.Tensor | None = None,
    ) -> None:
        """Set the scalers from training data: x (N, 6), disp (N, S, 2), scalars (N, 4) with masks
        (N, 4), capacity (N, 2) (log N bound, exact flag): the fields of a `TrainingData`."""
        data = TrainingData(x, disp, scalars, masks, capacity)
        self.x_mean.copy_(x.mean(0))
        self.x_std.copy_(x.std(0).clamp_min(1e-8))
        ok = data.force_reached > 0  # rows whose flank is valid
        self.d_mean.copy_(disp[ok].mean(dim=(0, 1)))
        self.d_std.copy_(disp[ok].std(dim=(0, 1)).clamp_min(1e-8))
        for j in range(len(SCALARS)):
            if SCALARS[j] == "overshot_logit":
                continue  # a logit: left unscaled
            v = scalars[masks[:, j] > 0, j]  # scalar target j where the row has it
            if len(v) > 1:
                self.s_mean[j], self.s_std[j] = v.mean(), v.std().clamp_min(1e-8)
        if capacity is not None:
            c = data.log_capacity[data.not_failed > 0]
            if len(c) > 1:
                self.c_mean[0], self.c_std[0] = c.mean(), c.std().clamp_min(1e-8)

    def normalised(
        self, x: torch.Tensor, with_capacity: bool = True
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]:
        """Member outputs in normalised units: (K, B, S, 2) displacements, (K, B, 4) scalars and
        (K, B, 2) log capacities (mean, raw spread: see `capacity_spread`; None unless with_capacity)."""
        z = (x - self.x_mean) / self.x_std
        if self.training or self.config["kind"] != "mlp":
            outs = [m(z, with_capacity) for m in self.members]
            flank, scalars = (torch.stack([o[i] for o in outs]) for i in range(2))
            return flank, scalars, torch.stack([o[2] for o in outs]) if with_capacity else None
        flank = self._head("flank", z).view(len(self.members), -1, self.config["n_stations"], 2)
        capacity = self._head("capacity", z[:, CAPACITY_COLUMNS]) if with_capacity else None
        return flank, self._head("scalars", z), capacity

    def members_physical(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
        """Per-member outputs in physical units: flank (K, B, S, 2) mm, scalars (K, B, 4) and the
        log capacity's mean and spread ((K, B), (K, B); log N)."""
        d, s, c = self.normalised(x)
        flank = self.straight + d * self.d_std + self.d_mean
        return flank, s * self.s_std + self.s_mean, self._capacity_physical(c)

    @staticmethod
    def capacity_spread(raw: torch.Tensor) -> torch.Tensor:
        """The spread of the log capacity in normalised units from the head's raw output (> 0)."""
        return nn.functional.softplus(raw) + 1e-3

    def _capacity_physical(self, c: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return c[..., 0] * self.c_std + self.c_mean, self.capacity_spread(c[..., 1]) * self.c_std

    def quality_head(self, x: torch.Tensor) -> torch.Tensor:
        """Per-member quality-head outputs in physical units, (K, B, 4): the cheap part for search."""
        z = (x - self.x_mean) / self.x_std
        return self._head("scalars", z) * self.s_std + self.s_mean

    def log_capacity(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Per-member log capacity, mean and spread ((K, B), (K, B); log N), for raw inputs x (B, 6)
        (F is not used)."""
        return self._capacity_physical(self.capacity_normalised(x))

    def capacity_normalised(self, x: torch.Tensor) -> torch.Tensor:
        """The capacity heads alone, (K, B, 2) in normalised units (see `capacity_nll`), for raw
        inputs x (B, 6): what training the capacity heads on their own needs."""
        z = (x - self.x_mean) / self.x_std
        return self._head("capacity", z[:, CAPACITY_COLUMNS])

    def search_heads(
        self, x: torch.Tensor, dtype: torch.dtype = torch.float32
    ) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
        """`quality_head(x)` and `log_capacity(x)` at once, what a design search evaluates.

        In eval mode both heads of all K members run as one chain of 2K batched matmuls (the
        capacity head's weights padded: a zero row for F in, zero columns out; the narrower head's
        hidden layers padded with zero units), half the calls.
        dtype: of the matmuls (eval mode); torch.bfloat16 is for screening many designs fast
        (3 significant digits), the outputs are float32 either way.
        """
        if self.training:
            return self.quality_head(x), self.log_capacity(x)
        K = len(self.members)
        z = ((x - self.x_mean) / self.x_std).expand(2 * K, *x.shape)
        h = run_stacked(self._stacks().search(dtype), z.to(dtype)).float()
        return h[:K] * self.s_std + self.s_mean, self._capacity_physical(h[K:, :, :2])

    def feasibility(self, log_capacity: tuple[torch.Tensor, torch.Tensor], force: torch.Tensor) -> torch.Tensor:
        """Each member's P(force < capacity), shape (K, ...) of the log capacity's (mean, spread);
        force N broadcasts. Each member's capacity is log-normal; the calibrated `capacity_scale`
        widens (or narrows) the spreads as objects the heads never saw asked (`surrogate.calibration`)."""
        mean, spread = log_capacity
        z = (mean - torch.log(force)) / (self.capacity_scale * spread)
        return 0.5 * (1.0 + torch.erf(z / math.sqrt(2.0)))

    def _head(self, name: str, z: torch.Tensor) -> torch.Tensor:
        """One MLP head of every member on normalised inputs z (B, n): (K, B, n_out).

        In eval mode the K members run as one batched matmul per layer (their weights stacked
        once), which is what makes a design search take milliseconds rather than tens of them.
        """
        if self.training:
            return torch.stack([getattr(m, name)(z) for m in self.members])
        return run_stacked(self._stacks().head(name), z.expand(len(self.members), *z.shape))

    def _stacks(self) -> HeadStacks:
        if getattr(self, "_stack_cache", None) is None:
            self._stack_cache = HeadStacks(self.members)
        return self._stack_cache

    def train(self, mode: bool = True) -> Surrogate:
        self._stack_cache = None  # the weights may change: restack on the next eval call
        return super().train(mode)

    def load_state_dict(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        self._stack_cache = None
        return super().load_state_dict(*args, **kwargs)

    def forward(self, x: torch.Tensor) -> Prediction:
        """Ensemble prediction for raw inputs x (B, 6) in the units of INPUTS; differentiable in x."""
        flank, s, c = self.members_physical(x)
        p = self.feasibility(c, x[:, INPUTS.index("F")])  # per member

        def ms(t: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
            return t.mean(0), (t.std(0, unbiased=False) if t.shape[0] > 1 else torch.zeros_like(t[0]))

        fl, fl_s = ms(flank)
        q, q_s = ms(s[..., 0])
        pf, pf_s = ms(p)
        st, st_s = ms(s[..., 2])
        cf, cf_s = ms(s[..., 3])
        cap, cap_between = ms(c[0])
        cap_s = torch.sqrt(cap_between**2 + ((self.capacity_scale * c[1]) ** 2).mean(0))
        overshot = torch.sigmoid(s[..., 1]).mean(0)
        return Prediction(fl, fl_s, q, q_s, pf, pf_s, st, st_s, cf, cf_s, torch.exp(cap), cap_s, overshot)

    def capacity_nll(self, c: torch.Tensor, capacity: torch.Tensor) -> torch.Tensor:
        """The censored (Tobit) negative log likelihood of each member's capacity head, (K, B).

        c: (K, B, 2) the head's normalised output (see `normalised`); capacity: (B, 2) the log
        capacity (log N) and 1 where the FE met a limit point or the stroke limit (the density
        there), 0 where it only reached the target or probe force (P(capacity > bound))."""
        log_bound, exact = capacity.unbind(1)
        spread = self.capacity_spread(c[..., 1])
        z = (c[..., 0] - (log_bound - self.c_mean) / self.c_std) / spread
        return torch.where(exact > 0, 0.5 * z**2 + torch.log(spread), -torch.special.log_ndtr(z))

    @torch.no_grad()
    def calibrate_capacity(self, x: torch.Tensor, capacity: torch.Tensor, valid: torch.Tensor) -> float:
        """Set `capacity_scale` from held-out rows whose capacity the FE measured exactly.

        x (N, 6); capacity (N, 2) (log N, exact flag); valid (N,) not failed. See `spread_scale`.
        Returns the scale (unchanged when too few rows are exact).
        """
        log_capacity, exact_flag = capacity.unbind(1)
        exact = (exact_flag > 0) & (valid > 0)
        was = self.training
        self.eval()
        mean, spread = self.log_capacity(x[exact])
        self.train(was)
        scale = spread_scale(mean, spread, log_capacity[exact])
        if math.isfinite(scale):
            self.capacity_scale.fill_(scale)
        return float(self.capacity_scale)

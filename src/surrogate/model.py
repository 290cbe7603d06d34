"""The surrogate networks and their LightningModule.

Inputs (B, 6): a (mm), h (mm), F (N), a1 (mm), a2 (mm), e2, normalised inside the model. Outputs:
the deformed front flank (B, 64, 2) mm as a displacement from the straight flank, and the quality
head: w_G of a feasible grasp, an over-shot logit, the max stress (MPa) and the closing force
reached (N). A deep ensemble of K members gives a predictive standard deviation for each output.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import lightning as L
import torch
from torch import nn

__all__ = ["INPUTS", "SCALARS", "Surrogate", "SurrogateModule", "Prediction"]

INPUTS = ("a", "h", "F", "a1", "a2", "e2")
SCALARS = ("quality", "overshot_logit", "max_stress", "contact_force")  # the quality head, in order


def _mlp(n_in: int, width: int, depth: int, n_out: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(depth):
        layers += [nn.Linear(n_in if i == 0 else width, width), nn.SiLU()]
    layers.append(nn.Linear(width, n_out))
    return nn.Sequential(*layers)


class FlankMLP(nn.Module):
    """All flank stations at once: (B, 6) normalised inputs -> (B, n_stations, 2)."""

    def __init__(self, width: int, depth: int, n_stations: int) -> None:
        super().__init__()
        self.n_stations = n_stations
        self.net = _mlp(len(INPUTS), width, depth, 2 * n_stations)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x).view(-1, self.n_stations, 2)


class FlankField(nn.Module):
    """A coordinate network g(inputs, s) -> flank displacement at arc length s in [0, 1].

    s enters through Fourier features sin/cos(2^k pi s), k < n_frequencies, so the field resolves
    the flank's bends; it is evaluated at the n_stations stations of the dataset.
    """

    def __init__(self, width: int, depth: int, n_stations: int, n_frequencies: int) -> None:
        super().__init__()
        s = torch.linspace(0.0, 1.0, n_stations)
        k = 2.0 ** torch.arange(n_frequencies) * math.pi
        features = torch.cat([s[:, None], torch.sin(s[:, None] * k), torch.cos(s[:, None] * k)], dim=1)
        self.register_buffer("features", features)  # (n_stations, 1 + 2 n_frequencies)
        self.net = _mlp(len(INPUTS) + features.shape[1], width, depth, 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        B, S = x.shape[0], self.features.shape[0]
        z = torch.cat([x[:, None, :].expand(B, S, x.shape[1]), self.features[None].expand(B, S, -1)], dim=2)
        return self.net(z)


class Member(nn.Module):
    """One ensemble member: a deformation head and a quality head on the same inputs."""

    def __init__(self, kind: str, width: int, depth: int, n_stations: int, n_frequencies: int) -> None:
        super().__init__()
        if kind == "mlp":
            self.flank = FlankMLP(width, depth, n_stations)
        elif kind == "neural_field":
            self.flank = FlankField(width, depth, n_stations, n_frequencies)
        else:
            raise ValueError(f"model.kind = {kind!r}: must be mlp or neural_field")
        self.scalars = _mlp(len(INPUTS), width, depth, len(SCALARS))

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.flank(x), self.scalars(x)


@dataclass
class Prediction:
    """Ensemble mean and standard deviation, in physical units.

    flank: (B, S, 2) mm, finger frame; quality: (B,) w_G if feasible; feasible: (B,) probability
    of not over-shooting; max_stress: (B,) MPa; contact_force: (B,) N; *_std alike.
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


class Surrogate(nn.Module):
    """A deep ensemble with its input and output scalers (buffers, saved with the weights).

    Args:
        kind: "mlp" or "neural_field" (the deformation head).
        width, depth: hidden layer width and count of every head.
        ensemble: number of members K >= 1.
        n_stations: flank stations; finger_length: L, mm (the straight flank is y = s L).
        n_frequencies: Fourier features of s (neural_field only).
    """

    def __init__(self, kind: str = "mlp", width: int = 256, depth: int = 3, ensemble: int = 5,
                 n_stations: int = 64, finger_length: float = 100.0, n_frequencies: int = 6) -> None:
        super().__init__()
        if ensemble < 1:
            raise ValueError(f"model.ensemble = {ensemble}: need at least one member")
        self.config = dict(kind=kind, width=width, depth=depth, ensemble=ensemble, n_stations=n_stations,
                            finger_length=finger_length, n_frequencies=n_frequencies)
        self.members = nn.ModuleList(Member(kind, width, depth, n_stations, n_frequencies) for _ in range(ensemble))
        s = torch.linspace(0.0, 1.0, n_stations)
        self.register_buffer("straight", torch.stack([torch.zeros_like(s), s * finger_length], dim=1))
        for name, size in (("x_mean", len(INPUTS)), ("x_std", len(INPUTS)), ("d_mean", 2), ("d_std", 2),
                           ("s_mean", len(SCALARS)), ("s_std", len(SCALARS))):
            self.register_buffer(name, torch.zeros(size) if "mean" in name else torch.ones(size))

    def fit_scalers(self, x: torch.Tensor, disp: torch.Tensor, scalars: torch.Tensor, masks: torch.Tensor) -> None:
        """Set the scalers from training data: x (N, 6), disp (N, S, 2), scalars (N, 4) with masks (N, 4)."""
        self.x_mean.copy_(x.mean(0))
        self.x_std.copy_(x.std(0).clamp_min(1e-8))
        ok = masks[:, 2] > 0  # rows whose flank is valid (the force was reached)
        self.d_mean.copy_(disp[ok].mean(dim=(0, 1)))
        self.d_std.copy_(disp[ok].std(dim=(0, 1)).clamp_min(1e-8))
        for j in range(len(SCALARS)):
            if SCALARS[j] == "overshot_logit":
                continue  # a logit: left unscaled
            v = scalars[masks[:, j] > 0, j]
            if len(v) > 1:
                self.s_mean[j], self.s_std[j] = v.mean(), v.std().clamp_min(1e-8)

    def normalised(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Member outputs in normalised units: (K, B, S, 2) displacements and (K, B, 4) scalars."""
        z = (x - self.x_mean) / self.x_std
        outs = [m(z) for m in self.members]
        return torch.stack([o[0] for o in outs]), torch.stack([o[1] for o in outs])

    def members_physical(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Per-member outputs in physical units: flank (K, B, S, 2) mm and scalars (K, B, 4)."""
        d, s = self.normalised(x)
        flank = self.straight + d * self.d_std + self.d_mean
        return flank, s * self.s_std + self.s_mean

    def quality_head(self, x: torch.Tensor) -> torch.Tensor:
        """Per-member quality-head outputs in physical units, (K, B, 4): the cheap part for search.

        In eval mode the K members run as one batched matmul per layer (their weights stacked
        once), which is what makes a design search take milliseconds rather than tens of them.
        """
        z = (x - self.x_mean) / self.x_std
        if self.training:
            out = torch.stack([m.scalars(z) for m in self.members])
        else:
            layers = self._stacked_scalars()
            h = z.expand(len(self.members), *z.shape)
            for i, (w, b) in enumerate(layers):
                h = torch.baddbmm(b, h, w)
                if i < len(layers) - 1:
                    h = nn.functional.silu(h)
            out = h
        return out * self.s_std + self.s_mean

    def _stacked_scalars(self) -> list[tuple[torch.Tensor, torch.Tensor]]:
        if getattr(self, "_stack_cache", None) is None:
            linears = [[mod for mod in m.scalars if isinstance(mod, nn.Linear)] for m in self.members]
            self._stack_cache = [
                (torch.stack([ls[i].weight.detach().T for ls in linears]), torch.stack([ls[i].bias.detach()[None, :] for ls in linears]))
                for i in range(len(linears[0]))
            ]
        return self._stack_cache

    def train(self, mode: bool = True) -> "Surrogate":
        self._stack_cache = None  # the weights may change: restack on the next eval call
        return super().train(mode)

    def load_state_dict(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        self._stack_cache = None
        return super().load_state_dict(*args, **kwargs)

    def forward(self, x: torch.Tensor) -> Prediction:
        """Ensemble prediction for raw inputs x (B, 6) in the units of INPUTS; differentiable in x."""
        flank, s = self.members_physical(x)
        p = torch.sigmoid(-s[..., 1])  # probability of *not* over-shooting, per member

        def ms(t: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
            return t.mean(0), (t.std(0, unbiased=False) if t.shape[0] > 1 else torch.zeros_like(t[0]))

        fl, fl_s = ms(flank)
        q, q_s = ms(s[..., 0])
        pf, pf_s = ms(p)
        st, st_s = ms(s[..., 2])
        cf, cf_s = ms(s[..., 3])
        return Prediction(fl, fl_s, q, q_s, pf, pf_s, st, st_s, cf, cf_s)


class SurrogateModule(L.LightningModule):
    """Training of a Surrogate: masked losses on both heads, summed over the ensemble members.

    Batches: (x (B, 6), disp (B, S, 2) mm, scalars (B, 4), masks (B, 4)); the masks say which
    targets a row has (w_G only for feasible grasps, the flank and stress only where the force was
    reached, nothing for failed cases).
    """

    def __init__(self, model: dict, optim: dict, loss_weights: dict) -> None:
        super().__init__()
        self.save_hyperparameters()
        self.net = Surrogate(**model)

    def losses(self, batch: tuple[torch.Tensor, ...]) -> dict[str, torch.Tensor]:
        """Each head's masked loss, averaged over the members, and their weighted `total`."""
        x, disp, scalars, masks = batch
        d_pred, s_pred = self.net.normalised(x)  # (K, B, S, 2), (K, B, 4)
        d_true = (disp - self.net.d_mean) / self.net.d_std
        s_true = (scalars - self.net.s_mean) / self.net.s_std
        m_flank = masks[:, 2]
        flank = (((d_pred - d_true) ** 2).mean(dim=(2, 3)) * m_flank).sum(1) / m_flank.sum().clamp_min(1)
        losses = {"flank": flank.mean()}
        for j, name in enumerate(SCALARS):
            m = masks[:, j]
            if name == "overshot_logit":
                target = scalars[:, j].expand_as(s_pred[..., j])
                per = nn.functional.binary_cross_entropy_with_logits(s_pred[..., j], target, reduction="none")
            else:
                per = (s_pred[..., j] - s_true[:, j]) ** 2
            losses[name] = ((per * m).sum(1) / m.sum().clamp_min(1)).mean()
        w = self.hparams.loss_weights
        losses["total"] = sum(w.get(k, 1.0) * v for k, v in losses.items())
        return losses

    def _loss(self, batch: tuple[torch.Tensor, ...], stage: str) -> torch.Tensor:
        losses = self.losses(batch)
        batch_size = batch[0].shape[0]
        self.log(f"{stage}/loss", losses["total"], on_epoch=True, on_step=False, prog_bar=stage == "val", batch_size=batch_size)
        for k, v in losses.items():
            if k != "total":
                self.log(f"{stage}/loss_{k}", v, on_epoch=True, on_step=False, batch_size=batch_size)
        return losses["total"]

    def training_step(self, batch: tuple[torch.Tensor, ...], batch_idx: int) -> torch.Tensor:
        return self._loss(batch, "train")

    def validation_step(self, batch: tuple[torch.Tensor, ...], batch_idx: int) -> None:
        self._loss(batch, "val")

    def configure_optimizers(self):  # type: ignore[override]
        o = self.hparams.optim
        opt = torch.optim.AdamW(self.parameters(), lr=o["lr"], weight_decay=o["weight_decay"])
        steps = self.trainer.estimated_stepping_batches
        sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=o["lr"], total_steps=max(int(steps), 1), pct_start=0.1)
        return {"optimizer": opt, "lr_scheduler": {"scheduler": sched, "interval": "step"}}

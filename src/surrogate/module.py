"""Training of a Surrogate as a LightningModule: masked losses on the flank and quality heads, the
one-cycle schedule. The capacity heads are trained apart, after it (`calibration.fit_capacity_heads`).

Kept apart from the networks (surrogate.model) so that what only predicts, a design query or a
served model, never imports Lightning.
"""

from __future__ import annotations

import lightning as L
import torch
from torch import nn

from .fit_numerics import one_cycle
from .model import SCALARS, Surrogate
from .targets import TrainingData

__all__ = ["SurrogateModule"]


class SurrogateModule(L.LightningModule):
    """Training of a Surrogate: masked losses on both heads, summed over the ensemble members.

    Batches: the five fields of a `TrainingData` (x (B, 6), disp (B, S, 2) mm, scalars (B, 4),
    masks (B, 4), capacity (B, 2)), as a TensorDataset of one yields them; the masks say which
    targets a row has (w_G only for feasible grasps, the flank and stress only where the force was
    reached, nothing for failed cases). The capacity heads are neither run nor optimised here: a
    case's K rows share one capacity, so they over-fit on the schedule that suits the other heads
    (trained in the fit and kept at their best validation epoch, before the schedule had annealed,
    their held-out error on tpu95a was 0.064; trained apart on a whole schedule of their own, 0.056).
    """

    def __init__(self, model: dict, optim: dict, loss_weights: dict) -> None:
        super().__init__()
        # Kept in the checkpoint, not logged: training.run logs the whole config once.
        self.save_hyperparameters(logger=False)
        self.net = Surrogate(**model)
        self._epoch_sums: dict[str, dict] = {}  # per stage: the epoch's loss sums so far, and its rows

    def losses(self, batch: TrainingData | tuple[torch.Tensor, ...]) -> dict[str, torch.Tensor]:
        """Each head's masked loss, averaged over the members, and their weighted `total`; batch:
        a TrainingData, or its five fields in order (what the loaders yield)."""
        data = TrainingData(*batch)
        d_pred, s_pred, _ = self.net.normalised(data.x, with_capacity=False)  # (K, B, S, 2), (K, B, 4)
        d_true = (data.disp - self.net.d_mean) / self.net.d_std
        s_true = (data.scalars - self.net.s_mean) / self.net.s_std
        m_flank = data.force_reached
        flank = (((d_pred - d_true) ** 2).mean(dim=(2, 3)) * m_flank).sum(1) / m_flank.sum().clamp_min(1)
        losses = {"flank": flank.mean()}
        for j, name in enumerate(SCALARS):
            m = data.masks[:, j]  # where the row has scalar target j
            if name == "overshot_logit":
                target = data.scalars[:, j].expand_as(s_pred[..., j])
                per = nn.functional.binary_cross_entropy_with_logits(s_pred[..., j], target, reduction="none")
            else:
                per = (s_pred[..., j] - s_true[:, j]) ** 2
            losses[name] = ((per * m).sum(1) / m.sum().clamp_min(1)).mean()
        w = self.hparams.loss_weights
        losses["total"] = sum(w.get(k, 1.0) * v for k, v in losses.items())
        return losses

    def _loss(self, batch: tuple[torch.Tensor, ...], batch_idx: int, stage: str) -> torch.Tensor:
        """The step's total loss; the epoch's means are logged once, at its last batch.

        Each `self.log` call walks all of the epoch's logged results, and nine keys at every step
        were a few percent of a fit step (in alternated fits, old against new: 41.2 / 44.3 ms and
        43.0 / 39.6 ms medians, so within this machine's noise). The mean over the batches weighted
        by their rows is what Lightning's own on_epoch reduction gives: the logged values are the same."""
        losses = self.losses(batch)
        rows = batch[0].shape[0]
        if batch_idx == 0:
            self._epoch_sums[stage] = {k: 0.0 for k in losses} | {"rows": 0}
        sums = self._epoch_sums[stage]
        for k, v in losses.items():
            sums[k] = sums[k] + v.detach() * rows
        sums["rows"] += rows
        if batch_idx + 1 == self._batches(stage):
            n = sums.pop("rows")
            means = {f"{stage}/loss" if k == "total" else f"{stage}/loss_{k}": v / n for k, v in sums.items()}
            self.log_dict(means, on_epoch=True, on_step=False, batch_size=n)
        return losses["total"]

    def _batches(self, stage: str) -> int:
        """Batches in this epoch of `stage` (limit_*_batches and the sanity check counted)."""
        trainer = self.trainer
        if stage == "train":
            return int(trainer.num_training_batches)
        return int((trainer.num_sanity_val_batches if trainer.sanity_checking else trainer.num_val_batches)[0])

    def training_step(self, batch: tuple[torch.Tensor, ...], batch_idx: int) -> torch.Tensor:
        return self._loss(batch, batch_idx, "train")

    def validation_step(self, batch: tuple[torch.Tensor, ...], batch_idx: int) -> None:
        self._loss(batch, batch_idx, "val")

    def configure_optimizers(self):  # type: ignore[override]
        o = self.hparams.optim
        # fused: one kernel over all tensors, where the default on the CPU loops over the 24 per
        # member (a fifth of a step's time at width 256); the same update to round-off.
        params = [p for name, p in self.named_parameters() if ".capacity." not in name]  # trained apart
        opt = torch.optim.AdamW(params, lr=o["lr"], weight_decay=o["weight_decay"], fused=True)
        steps = self.trainer.estimated_stepping_batches
        sched = one_cycle(opt, o["lr"], int(steps))
        return {"optimizer": opt, "lr_scheduler": {"scheduler": sched, "interval": "step"}}

"""Callbacks of the fit: progress a person can follow, and the capacity heads' best epoch.

On a terminal, `FitProgress` draws a single bar over all epochs with the elapsed time, the time
left and the latest losses. When the output is not a terminal (CI, a log file, `make train | tee`),
it logs a line every few epochs instead: the epoch, the losses and the time left, which a bar's
carriage returns would garble.
"""

from __future__ import annotations

import logging
import math
import sys
import time
from typing import Any

import lightning as L
from tqdm.auto import tqdm

from ._checks import whole_number

__all__ = ["FitProgress", "BestCapacityEpoch", "check_capacity_patience", "without_lightning_tips"]

log = logging.getLogger(__name__)


def _not_a_tip(record: logging.LogRecord) -> bool:
    return not str(record.msg).startswith("💡 Tip")


def without_lightning_tips() -> None:
    """Drop the advertisement Lightning logs at every Trainer it makes without its own cloud logger
    ("💡 Tip: For seamless cloud logging ..."); its other lines (devices, why a fit stopped) stay."""
    rank_zero = logging.getLogger("lightning.pytorch.utilities.rank_zero")
    if _not_a_tip not in rank_zero.filters:
        rank_zero.addFilter(_not_a_tip)


class FitProgress(L.Callback):
    """A Lightning callback: progress over the whole fit.

    Args:
        enabled: False shows nothing.
        lines: None decides by whether stderr is a terminal (a bar there, log lines elsewhere);
            True forces log lines, False the bar.
        every: log-line spacing, in epochs; None gives about 20 lines over the fit.
    """

    def __init__(self, enabled: bool = True, *, lines: bool | None = None, every: int | None = None) -> None:
        self.enabled = enabled
        self.lines = (not sys.stderr.isatty()) if lines is None else lines
        self.every = every
        self._bar: Any = None
        self._start = 0.0

    def on_fit_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._start = time.perf_counter()
        if not self.enabled:
            return
        total = int(trainer.max_epochs or 1)
        if self.every is None:
            self.every = max(1, math.ceil(total / 20))
        if not self.lines:
            self._bar = tqdm(total=total, unit="epoch", desc="training", dynamic_ncols=True)

    def on_train_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if not self.enabled or trainer.sanity_checking:
            return
        epoch, total = trainer.current_epoch + 1, int(trainer.max_epochs or 1)
        metrics = {k: float(v) for k, v in trainer.callback_metrics.items() if k in ("train/loss", "val/loss")}
        if self._bar is not None:
            self._bar.set_postfix({k.split("/")[0]: f"{v:.4g}" for k, v in metrics.items()}, refresh=False)
            self._bar.update(1)
            return
        if epoch % (self.every or 1) == 0 or epoch == total:
            elapsed = time.perf_counter() - self._start
            left = elapsed / epoch * (total - epoch)
            losses = "  ".join(f"{k} {v:.4g}" for k, v in metrics.items())
            log.info("epoch %d/%d  %s  (%.0f s, about %.0f s left)", epoch, total, losses, elapsed, left)

    def on_fit_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def check_capacity_patience(patience: object) -> None:
    """Refuse a train.capacity_patience that is not an integer >= 1 or None (ValueError)."""
    if patience is not None and not (whole_number(patience) and patience >= 1):
        raise ValueError(f"train.capacity_patience = {patience!r}: must be an integer >= 1, or null (never stop)")


class BestCapacityEpoch(L.Callback):
    """Keep the capacity heads of the epoch where their validation loss was lowest, and stop
    training them once it has not fallen for `patience` epochs.

    A case gives K rows (one per force) with one capacity, so the capacity heads see each
    (design, object) K times an epoch, and they over-fit long before the flank and quality heads
    stop improving: their validation likelihood turns and climbs while the others still fall.
    The checkpoint follows the other heads (`val/loss_heads`); this callback copies the capacity
    heads' weights at their own best epoch and puts them back when the fit ends. Past the
    patience their weights are frozen (no gradients: their backward pass is spared, and the
    gradient clip's one norm covers the other heads alone); the training losses leave them out
    from then on (`train/loss` drops their term), the validation losses keep them.

    Attributes:
        best_epoch: 1-based epoch whose capacity heads were kept (0 before any validation).
        best_loss: their validation loss.
        frozen_epoch: 1-based epoch after which they were frozen (0 while they train).
    """

    def __init__(self, monitor: str = "val/loss_capacity", patience: int | None = None) -> None:
        check_capacity_patience(patience)
        self.monitor = monitor
        self.patience = patience
        self.best_epoch = 0
        self.best_loss = math.inf
        self.frozen_epoch = 0
        self._state: dict | None = None

    def on_validation_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if trainer.sanity_checking or self.monitor not in trainer.callback_metrics:
            return
        loss = float(trainer.callback_metrics[self.monitor])
        epoch = trainer.current_epoch + 1
        if loss < self.best_loss:
            self.best_loss, self.best_epoch = loss, epoch
            self._state = {k: v.detach().clone() for k, v in pl_module.state_dict().items() if ".capacity." in k}
        if self.patience is not None and not self.frozen_epoch and epoch - self.best_epoch >= self.patience:
            self.frozen_epoch = epoch
            self._set_training(pl_module, False)
            log.info("capacity heads frozen after epoch %d: their best was epoch %d", epoch, self.best_epoch)

    def restore(self, pl_module: L.LightningModule) -> None:
        """Put the best epoch's capacity heads into pl_module (after any checkpoint is loaded)."""
        self._set_training(pl_module, True)
        if self._state is not None:
            pl_module.load_state_dict(self._state, strict=False)

    @staticmethod
    def _set_training(pl_module: L.LightningModule, on: bool) -> None:
        for name, param in pl_module.named_parameters():
            if ".capacity." in name:
                # Off, the optimiser skips them: zero_grad sets their gradients to None, and
                # AdamW and the clip pass over a parameter without one.
                param.requires_grad_(on)

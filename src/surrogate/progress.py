"""The fit's progress, as a person can follow it.

On a terminal, `FitProgress` draws a single bar over all epochs with the elapsed time, the time
left and the latest losses. When the output is not a terminal (CI, a log file, `make train | tee`),
it logs a line every few epochs instead: the epoch, the losses and the time left, which a bar's
carriage returns would garble.
"""

from __future__ import annotations

import logging
import math

import lightning as L

from ._bar import BarOrLines

__all__ = ["FitProgress", "without_lightning_tips"]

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
    """A Lightning callback: progress over the whole fit, in epochs, with the losses (`BarOrLines`).

    Args:
        enabled: False shows nothing.
        lines: None decides by whether stderr is a terminal (a bar there, log lines elsewhere);
            True forces log lines, False the bar.
        every: log-line spacing, in epochs; None gives about 20 lines over the fit.
    """

    def __init__(self, enabled: bool = True, *, lines: bool | None = None, every: int | None = None) -> None:
        self.enabled, self.lines, self.every = enabled, lines, every
        self._bar: BarOrLines | None = None

    def on_fit_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        total = int(trainer.max_epochs or 1)
        every = self.every or max(1, math.ceil(total / 20))
        shown = dict(enabled=self.enabled, lines=self.lines, every=every, logger=log, dynamic_ncols=True)
        self._bar = BarOrLines(total, "training", "epoch", **shown)

    def on_train_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if self._bar is None or trainer.sanity_checking:
            return
        metrics = {k: float(v) for k, v in trainer.callback_metrics.items() if k in ("train/loss", "val/loss")}
        postfix = {k.split("/")[0]: f"{v:.4g}" for k, v in metrics.items()}
        self._bar.update(1, postfix=postfix, detail="  ".join(f"{k} {v:.4g}" for k, v in metrics.items()))

    def on_fit_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

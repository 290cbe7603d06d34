"""What every fit shares, Lightning's and the capacity heads' alike: the one-cycle schedule and
flushed denormals. Kept apart from surrogate.module so that a process that only trains capacity
heads (a calibration fold's worker) never imports Lightning: 4.5 s of a spawned worker's 7.5 s
start-up here.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch

__all__ = ["one_cycle", "denormals_flushed"]


@contextmanager
def denormals_flushed() -> Iterator[None]:
    """Inside the block, floats below the smallest normal (1.2e-38 in float32) are flushed to zero
    on the CPU (`torch.set_flush_denormal`); the state found is put back at the end.

    Training can drive some of the heads' activations and gradients that small, and the CPU computes
    with them through slow microcode. From the tpu95a weights of FE revision 4 a fit step took
    40.2 ms with them and 31.8 ms flushed (medians of 3), and a calibration fold's capacity heads
    trained in 44 s against 24 s; from revision 5's the two are the same within noise
    (`python benchmarks/fit_denormals.py`). What is lost is below 1.2e-38: nothing a loss sees.
    The flag is the calling thread's; threads that torch starts inside the block inherit it.
    """
    was = _flushing()
    torch.set_flush_denormal(True)
    try:
        yield
    finally:
        torch.set_flush_denormal(was)


def _flushing() -> bool:
    """Whether this thread flushes denormals now: one times a denormal is then zero."""
    return float(torch.tensor(1e-40, dtype=torch.float32).mul(1.0)) == 0.0


def one_cycle(opt: torch.optim.Optimizer, lr: float, total_steps: int) -> torch.optim.lr_scheduler.OneCycleLR:
    """The one-cycle schedule of training: up to lr over the first 10% of the steps, then down.

    torch divides by zero when 10% of the steps is exactly one step (10 steps in all): the
    schedule then runs over one step more, which the run never reaches."""
    total = max(int(total_steps), 1)
    if 0.1 * total == 1.0:
        total += 1
    return torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=lr, total_steps=total, pct_start=0.1)

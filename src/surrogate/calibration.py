"""How wrong the capacity head is on objects it never saw: a cross-validated spread scale.

The spreads the capacity head learns are those of the objects it was trained on, and on an
unseen object its errors are larger. The validation split holds only a few object cells, which
can be easy by chance (on tpu95a its 8 cells asked for x 0.83, and so scaled the errors on the
test objects came out 1.4 times the spreads). So the scale comes from out-of-fold predictions
instead, over many more cells: the training object
cells are split into folds, and for each fold fresh capacity heads, trained as the real ones (the
same members, epochs, batches and optimiser, on the other folds), predict its rows.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from ._pool import process_map
from .fit_numerics import denormals_flushed, one_cycle
from .model import CAPACITY_COLUMNS, Surrogate, linear_layers, run_stacked, spread_scale, stack_layers
from .targets import TrainingData

__all__ = ["fit_capacity_heads", "fit_and_predict", "out_of_fold", "cross_validated_scale"]


def fit_capacity_heads(
    net: Surrogate,
    data: TrainingData,
    *,
    epochs: int,
    batch_size: int,
    optim: dict,
    seed: int,
    clip: float | None = None,
) -> Surrogate:
    """Train only the capacity heads of `net` by their censored likelihood, as training does.

    data: the training rows (`training.to_tensors`); the scalers are set from them. AdamW with a
    one-cycle schedule over `epochs` at optim["lr"], optim["weight_decay"]; gradients clipped to
    norm `clip`. Training fits the real heads so once the other heads' fit is done, and the
    cross-validated heads alike.
    Returns net, in eval mode.
    """
    net.fit_scalers(*data)
    x, capacity = data.x, data.capacity
    rows = torch.nonzero(data.not_failed > 0).flatten()
    linears = linear_layers([m.capacity for m in net.members])
    # The K members' heads trained as one stack (a batched matmul per layer): the same updates
    # as K separate heads (AdamW is elementwise, the clip is over all of them alike), fewer calls.
    stack = [(w.requires_grad_(), b.requires_grad_()) for w, b in stack_layers(linears)]
    params = [p for layer in stack for p in layer]
    opt = torch.optim.AdamW(params, lr=optim["lr"], weight_decay=optim["weight_decay"], fused=True)
    n_batches = max(1, -(-len(rows) // batch_size))
    sched = one_cycle(opt, optim["lr"], epochs * n_batches)
    order = torch.Generator().manual_seed(seed)
    z = ((x - net.x_mean) / net.x_std)[:, CAPACITY_COLUMNS]
    for _ in range(epochs):
        shuffled = rows[torch.randperm(len(rows), generator=order)]
        for b in range(n_batches):
            i = shuffled[b * batch_size : (b + 1) * batch_size]
            out = run_stacked(stack, z[i].expand(len(linears), -1, -1))
            loss = net.capacity_nll(out, capacity[i]).mean()
            opt.zero_grad()
            loss.backward()
            if clip:
                nn.utils.clip_grad_norm_(params, clip)
            opt.step()
            sched.step()
    with torch.no_grad():
        for i, (w, bias) in enumerate(stack):
            for k, ls in enumerate(linears):
                ls[i].weight.copy_(w[k].T)
                ls[i].bias.copy_(bias[k, 0])
    return net.eval()


def fit_and_predict(args: tuple) -> tuple[torch.Tensor, torch.Tensor]:
    """Fresh capacity heads trained on some rows, predicting others: one fold of `out_of_fold`.

    args: (model_cfg, train tensors (as `fit_capacity_heads`), x_held (M, 6), seed, and the
    keywords of `fit_capacity_heads`), one tuple so that a process pool can map it; runs on one
    thread. Returns the log capacity's (mean, spread) (K, M) on x_held."""
    model_cfg, train, x_held, seed, kw = args
    torch.set_num_threads(1)  # one fold per worker: the workers share the cores
    torch.manual_seed(seed)
    with denormals_flushed():  # as in training (1.9 times faster on the FE revision 4 weights: see fit_numerics.py)
        net = fit_capacity_heads(Surrogate(**model_cfg), train, seed=seed, **kw)
    with torch.no_grad():
        return net.log_capacity(x_held)


def out_of_fold(
    model_cfg: dict,
    data: TrainingData,
    groups: np.ndarray,
    *,
    folds: int,
    epochs: int,
    batch_size: int,
    optim: dict,
    seed: int,
    clip: float | None = None,
    n_jobs: int = 1,
    progress: bool = True,
) -> dict[str, torch.Tensor]:
    """Out-of-fold log capacities over object cells.

    data: training tensors (as `fit_capacity_heads`); groups (N,): each row's object cell, whole
    cells go to one fold; folds >= 2. Every fold's heads (Surrogate(**model_cfg), seeded seed +
    fold) learn on the other folds and predict the fold's rows whose capacity is exact; n_jobs
    folds at a time, in worker processes when above 1 (the same numbers either way).
    Returns x (M, 6), mean and spread (K, M) log N, truth (M,) log N and fold (M,) of those rows.
    """
    cells = np.unique(groups)
    if not (isinstance(folds, int) and 2 <= folds <= len(cells)):
        raise ValueError(f"capacity_cv.folds = {folds!r}: must be an integer from 2 to the {len(cells)} object cells")
    np.random.default_rng(seed).shuffle(cells)
    x = data.x
    exact = (data.capacity_exact > 0) & (data.not_failed > 0)
    kw = dict(epochs=epochs, batch_size=batch_size, optim=optim, clip=clip)
    held = [torch.from_numpy(np.isin(groups, cells[k::folds])) for k in range(folds)]
    rows = [h & exact for h in held]
    jobs = [(model_cfg, data.subset(~h), x[r], seed + k, kw) for k, (h, r) in enumerate(zip(held, rows))]
    threads = torch.get_num_threads()  # a fold in this process runs on one thread too
    desc = "capacity spread, cross-validated"
    # spawned workers: this process already ran torch's thread pools, and a forked copy can hang
    results = process_map(fit_and_predict, jobs, n_jobs=n_jobs, desc=desc, unit="fold", progress=progress, spawn=True)
    torch.set_num_threads(threads)
    return {
        "x": torch.cat([x[r] for r in rows]),
        "mean": torch.cat([m for m, _ in results], 1),
        "spread": torch.cat([s for _, s in results], 1),
        "truth": torch.cat([data.log_capacity[r] for r in rows]),
        "fold": torch.cat([torch.full((int(r.sum()),), k) for k, r in enumerate(rows)]),
    }


def cross_validated_scale(model_cfg: dict, data: TrainingData, groups: np.ndarray, **kw) -> tuple[float, list[float]]:
    """The capacity spread scale from out-of-fold predictions (see `out_of_fold` for the
    arguments): (over all out-of-fold rows, of each fold; NaN where too few rows are exact);
    see `spread_scale`."""
    oof = out_of_fold(model_cfg, data, groups, **kw)

    def scale(rows: torch.Tensor) -> float:
        return spread_scale(oof["mean"][:, rows], oof["spread"][:, rows], oof["truth"][rows])

    return scale(torch.ones_like(oof["truth"], dtype=torch.bool)), [scale(oof["fold"] == k) for k in range(kw["folds"])]

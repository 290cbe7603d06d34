"""The capacity spread scale: exact on a known miscalibration; cross-validation for real on small data."""

import math

import numpy as np
import pytest
import torch
from conftest import compose_config

from surrogate.calibration import cross_validated_scale, fit_capacity_heads, out_of_fold
from surrogate.data import load_dataset
from surrogate.fit_numerics import one_cycle
from surrogate.model import Surrogate, spread_scale
from surrogate.training import object_cells, to_tensors

pytestmark = pytest.mark.slow  # trains capacity heads


def test_spread_scale_recovers_a_known_miscalibration():
    # Three members that agree, errors of std 0.2 where each member claims 0.1: the scale is 2.
    gen = torch.Generator().manual_seed(0)
    err = 0.2 * torch.randn(20000, generator=gen)
    mean = torch.stack([err, err, err])
    assert spread_scale(mean, torch.full_like(mean, 0.1), torch.zeros(20000)) == pytest.approx(2.0, rel=0.02)
    # Members that disagree by as much as the errors leave nothing for their own spreads to cover.
    split_members = torch.stack([err + 0.5, err - 0.5])
    assert spread_scale(split_members, torch.full_like(split_members, 0.1), torch.zeros(20000)) < 0.1
    # Four measured capacities say nothing about a spread.
    assert math.isnan(spread_scale(mean[:, :4], torch.full((3, 4), 0.1), torch.zeros(4)))


@pytest.fixture(scope="module")
def small(small_dataset):
    cfg = compose_config("+experiment=small")
    df = load_dataset(small_dataset)
    return cfg, df, to_tensors(df, float(cfg["geometry"]["L"]))


def test_fit_capacity_heads_learns_the_capacity_and_touches_nothing_else(small):
    cfg, _, data = small
    torch.manual_seed(0)
    net = Surrogate(width=32, depth=2, ensemble=2)
    net.fit_scalers(*data)
    x, capacity = data.x, data.capacity
    rows = data.not_failed > 0
    with torch.no_grad():
        before = net.capacity_nll(net.capacity_normalised(x[rows]), capacity[rows]).mean()
    flank = [p.detach().clone() for m in net.members for p in m.flank.parameters()]
    fit_capacity_heads(net, data, epochs=60, batch_size=32, optim={"lr": 3e-3, "weight_decay": 1e-5}, seed=0, clip=1.0)
    with torch.no_grad():
        after = net.capacity_nll(net.capacity_normalised(x[rows]), capacity[rows]).mean()
    assert float(after) < float(before) - 0.5
    assert all(torch.equal(a, p) for a, p in zip(flank, (p for m in net.members for p in m.flank.parameters())))
    assert not net.training


def test_cross_validated_scale_runs_out_of_fold_and_checks_its_folds(small):
    cfg, df, data = small
    cells = object_cells(df, cfg["data"], cfg["generate"])
    model = {"width": 32, "depth": 2, "ensemble": 2}
    kw = dict(epochs=20, batch_size=32, optim={"lr": 3e-3, "weight_decay": 1e-5}, seed=0, clip=1.0, progress=False)
    scale, per_fold = cross_validated_scale(model, data, cells, folds=2, **kw)
    assert 0.05 < scale < 20 and len(per_fold) == 2
    for folds in (1, len(np.unique(cells)) + 1, 2.5):
        with pytest.raises(ValueError, match="capacity_cv.folds"):
            cross_validated_scale(model, data, cells, folds=folds, **kw)


def test_out_of_fold_predicts_every_exact_row_once_and_workers_change_nothing(small):
    cfg, df, data = small
    cells = object_cells(df, cfg["data"], cfg["generate"])
    model = {"width": 32, "depth": 2, "ensemble": 2}
    kw = dict(
        folds=3, epochs=5, batch_size=32, optim={"lr": 3e-3, "weight_decay": 1e-5}, seed=0, clip=1.0, progress=False
    )
    serial = out_of_fold(model, data, cells, n_jobs=1, **kw)
    exact = (data.capacity_exact > 0) & (data.not_failed > 0)
    n_exact = int(exact.sum())
    assert serial["mean"].shape == (2, n_exact) and len(serial["truth"]) == n_exact
    assert sorted(serial["truth"].tolist()) == sorted(data.log_capacity[exact].tolist())
    # whole object cells go to one fold
    row_cell = {tuple(r): c for r, c in zip(data.x.tolist(), cells)}
    fold_of_cell = {}
    for r, k in zip(serial["x"].tolist(), serial["fold"].tolist()):
        assert fold_of_cell.setdefault(row_cell[tuple(r)], k) == k
    pooled = out_of_fold(model, data, cells, n_jobs=2, **kw)
    for key in ("mean", "spread", "truth"):
        assert torch.equal(serial[key], pooled[key])


@pytest.mark.parametrize("total", [1, 2, 9, 10, 11, 20])
def test_the_one_cycle_schedule_runs_any_number_of_steps(total):
    w = torch.zeros(1, requires_grad=True)
    opt = torch.optim.AdamW([w], lr=1e-3)
    sched = one_cycle(opt, 1e-3, total)
    for _ in range(total):
        opt.step()
        sched.step()
    assert 0 < opt.param_groups[0]["lr"] <= 1e-3

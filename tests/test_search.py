"""The design search's refinement on a landscape with a known maximum: the plateau the surrogate's
objective has, rising towards a feasibility edge where the steep penalty cuts it off."""

import math

import pytest
import torch

from surrogate.objective import _penalised
from surrogate.search import _rank, _refined

SPACE = {"a": (0.4, 1.6), "h": (4.0, 30.0)}
GRID = 15
CELL = ((SPACE["a"][1] - SPACE["a"][0]) / (GRID - 1), (SPACE["h"][1] - SPACE["h"][0]) / (GRID - 1))


class EdgeLandscape:
    """w_G = 0.9 + 0.004 h - 0.1 (a - 1)^2, P(feasible) a logistic step 0.05 mm wide at the edge
    h = 12 + 10 a (mm). Along the edge w_G rises until a = 1.2 mm, so the optimum is there, on
    the edge less c = 0.05 ln 9 mm (where P(feasible) = 0.9): a point of no grid, on the cliff."""

    min_feasible = 0.9

    def objective(self, net, a: torch.Tensor, h: torch.Tensor, dtype=torch.float32) -> dict:
        score = 0.9 + 0.004 * h - 0.1 * (a - 1.0) ** 2
        feasible = torch.sigmoid((12.0 + 10.0 * a - h) / 0.05)
        return {"score": score, "feasible": feasible, "objective": _penalised(score, feasible, self.min_feasible)}

    @staticmethod
    def best() -> tuple[float, float]:
        return 1.2, 24.0 - 0.05 * math.log(9.0)


@pytest.mark.parametrize("start", [(0.4, 4.0), (1.0, 17.0), (1.6, 30.0)])
def test_refinement_climbs_to_the_edge_and_never_falls(start):
    land = EdgeLandscape()
    a0, h0 = (torch.tensor([v]) for v in start)
    a, h = _refined(None, SPACE, land, (a0, h0), CELL, steps=8, resolution=0.05, tolerance=(0.0, 0.0))
    before = float(land.objective(None, a0, h0)["objective"][0])
    after = float(land.objective(None, a, h)["objective"][0])
    assert after >= before
    assert float(land.objective(None, a, h)["feasible"][0]) >= land.min_feasible


def test_refinement_from_the_grids_best_reaches_the_optimum_within_the_print_resolution():
    land = EdgeLandscape()
    ga, gh = (
        t.reshape(-1)
        for t in torch.meshgrid(torch.linspace(*SPACE["a"], GRID), torch.linspace(*SPACE["h"], GRID), indexing="ij")
    )
    best = int(land.objective(None, ga, gh)["objective"].argmax())
    a, h = _refined(None, SPACE, land, (ga[best : best + 1], gh[best : best + 1]), CELL, 8, 0.05, (0.0, 0.0))
    a_star, h_star = land.best()
    found = land.objective(None, a, h)
    optimum = land.objective(None, torch.tensor([a_star]), torch.tensor([h_star]))
    # w_G is flat along the edge near the optimum: within a print step of it, and on the edge
    assert abs(float(a[0]) - a_star) <= 0.05
    assert 0.9 <= float(found["feasible"][0]) <= 0.95
    assert float(found["objective"][0]) >= float(optimum["objective"][0]) - 1e-4


def test_a_design_a_hair_under_min_feasible_never_outranks_a_feasible_one():
    # The penalty's slope (10) is finite: 3e-6 under 0.9 costs 3e-5 of objective, less than the
    # 3.2e-4 of score the feasible design gives up. Ranked by the objective alone the first
    # design came first, and predict_design refused the query though the second meets it.
    land = EdgeLandscape()
    score = torch.tensor([0.68764, 0.68729, 0.9, 0.5])
    feasible = torch.tensor([0.899997, 0.91, 0.5, 0.95])
    contenders = {"score": score, "feasible": feasible, "objective": _penalised(score, feasible, land.min_feasible)}
    assert float(contenders["objective"][0]) > float(contenders["objective"][1])
    _, order = _rank(None, torch.zeros(4, 2), contenders, (0.0, 0.0), land)
    assert order.tolist() == [1, 3, 0, 2]  # the feasible by objective, then the rest by objective


def test_the_feasibility_threshold_has_one_default_everywhere():
    import inspect

    from conftest import compose_config

    from surrogate.cli import build_parser
    from surrogate.pareto import pareto_designs
    from surrogate.queries import MIN_FEASIBLE
    from surrogate.select import predict_design

    for fn in (predict_design, pareto_designs):
        assert inspect.signature(fn).parameters["min_feasible"].default == MIN_FEASIBLE
    assert build_parser().parse_args(["design", "--object", "chips_can", "--force", "3"]).min_feasible == MIN_FEASIBLE
    assert compose_config("+experiment=tpu95a")["evaluate"]["min_feasible"] == MIN_FEASIBLE  # evaluate scores it


class _TimedHeads:
    """A stand-in for a Surrogate's search heads that takes `seconds[dtype]` a call."""

    def __init__(self, seconds: dict) -> None:
        self.x_mean, self.x_std, self.seconds, self.calls = torch.zeros(6), torch.ones(6), seconds, []

    def search_heads(self, x, dtype):
        self.calls.append(dtype)
        import time

        time.sleep(self.seconds[dtype])


def test_the_screening_runs_in_bfloat16_only_where_it_is_timed_faster_and_hardware_may_have_it(monkeypatch):
    import surrogate.objective as objective

    fast_bf16 = {torch.float32: 0.004, torch.bfloat16: 0.001}
    monkeypatch.setattr(objective, "_bfloat16_in_hardware", lambda: True)
    assert objective._screening_dtype.__wrapped__(_TimedHeads(fast_bf16), 8, 1) is torch.bfloat16
    slow_bf16 = {torch.float32: 0.001, torch.bfloat16: 0.004}
    assert objective._screening_dtype.__wrapped__(_TimedHeads(slow_bf16), 8, 1) is torch.float32
    # Without bfloat16 units (an x86 CPU without AVX512-BF16 or AMX) nothing is timed: float32.
    monkeypatch.setattr(objective, "_bfloat16_in_hardware", lambda: False)
    heads = _TimedHeads(fast_bf16)
    assert objective._screening_dtype.__wrapped__(heads, 8, 1) is torch.float32 and heads.calls == []

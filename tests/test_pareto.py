"""Design trade-offs: the non-dominated filter and hypervolume against exact answers, the front on
a small trained model, constraints and force bands in predict_design, and the CLI."""

import json

import numpy as np
import pytest

from surrogate.pareto import hypervolume, non_dominated

IN_RANGE = {"a1": 30.0, "a2": 25.0, "e2": 0.8}


def test_non_dominated_keeps_exactly_the_points_nothing_beats():
    pts = np.array([[1, 5], [2, 4], [3, 3], [2, 2], [1, 5], [0, 6], [3, 1]], dtype=float)
    assert non_dominated(pts).tolist() == [True, True, True, False, False, True, False]
    rng = np.random.default_rng(0)
    cloud = rng.random((300, 3))
    keep = non_dominated(cloud)
    for i in np.flatnonzero(keep):  # brute force: nothing dominates a kept point ...
        assert not np.any(np.all(cloud >= cloud[i], 1) & np.any(cloud > cloud[i], 1))
    for i in np.flatnonzero(~keep):  # ... and something dominates each dropped one
        assert np.any(np.all(cloud >= cloud[i], 1) & np.any(cloud > cloud[i], 1))


def test_hypervolume_is_exact_on_boxes_and_staircases():
    ref = np.zeros(3)
    assert hypervolume(np.array([[1.0, 2.0, 3.0]]), ref) == pytest.approx(6.0)
    # two boxes overlapping in [0,1]^3: 2*1*1 + 1*2*1 - 1 = 3
    assert hypervolume(np.array([[2.0, 1.0, 1.0], [1.0, 2.0, 1.0]]), ref) == pytest.approx(3.0)
    stair = np.array([[1.0, 3.0], [2.0, 2.0], [3.0, 1.0]])
    assert hypervolume(stair, np.zeros(2)) == pytest.approx(6.0)
    assert hypervolume(np.array([[-1.0, 5.0, 5.0]]), ref) == 0.0  # below the reference: nothing
    rng = np.random.default_rng(1)  # Monte Carlo agrees on a random 3D set
    pts = rng.random((20, 3))
    samples = rng.random((200_000, 3))
    covered = np.any(np.all(samples[:, None, :] <= pts[None], axis=2), axis=1).mean()
    assert hypervolume(pts, ref) == pytest.approx(covered, abs=5e-3)


@pytest.mark.slow
def test_the_front_is_feasible_non_dominated_and_on_the_print_grid(trained):
    from surrogate.pareto import pareto_designs

    model = str(trained[2] / "models")
    front = pareto_designs(IN_RANGE, 2.0, model=model, min_feasible=0.0)
    assert len(front) >= 1 and {"a", "h", "quality", "margin", "stress", "feasible_prob"} <= set(front.columns)
    assert all(abs(v / 0.05 - round(v / 0.05)) < 1e-9 for v in [*front.a, *front.h])
    signed = np.column_stack([front.quality, front.margin, -front.stress])
    assert non_dominated(signed).sum() >= 1
    two = pareto_designs(IN_RANGE, 2.0, ("quality", "stress"), model=model, min_feasible=0.0)
    assert "margin" not in two.columns
    with pytest.raises(ValueError, match="objectives"):
        pareto_designs(IN_RANGE, 2.0, ("quality", "beauty"), model=model)
    checked = pareto_designs(IN_RANGE, 2.0, ("quality",), model=model, min_feasible=0.0, verify=True)
    assert {"fe_status", "fe_quality"} <= set(checked.columns)


@pytest.mark.slow
def test_constraints_are_held_or_the_answer_says_they_cannot_be(trained):
    from surrogate.select import NoFeasibleDesign, predict_design

    model = str(trained[2] / "models")
    free = predict_design(IN_RANGE, 2.0, model=model, min_feasible=0.0)
    with pytest.raises(NoFeasibleDesign, match=r"max_stress <= 0.01"):
        predict_design(IN_RANGE, 2.0, model=model, constraints={"max_stress": 0.01})
    loose = predict_design(IN_RANGE, 2.0, model=model, min_feasible=0.0, constraints={"max_stress": 1e3})
    assert (loose.a, loose.h) == (free.a, free.h)  # a constraint nothing comes near changes nothing
    with pytest.raises(NoFeasibleDesign, match=r"up to 7.5 N, .* at 8 N \(4 N with the margin 2\)"):
        predict_design(IN_RANGE, 4.0, model=model, constraints={"margin": 2.0})  # 8 N: beyond what was measured
    for bad in ({"max_stress": -1}, {"margin": 0.5}, {"beauty": 1.0}, {"margin": True}):
        with pytest.raises(ValueError, match="constraints"):
            predict_design(IN_RANGE, 2.0, model=model, constraints=bad)


@pytest.mark.slow
def test_a_force_band_is_the_worst_case_over_its_forces(trained):
    from surrogate.select import predict_design

    model = str(trained[2] / "models")
    band = predict_design(IN_RANGE, (1.0, 3.0), model=model, min_feasible=0.0)
    assert band.forces == [1.0, 1.5, 2.0, 2.5, 3.0]
    same = predict_design([IN_RANGE] * 5, [1.0, 1.5, 2.0, 2.5, 3.0], model=model, min_feasible=0.0)
    assert (band.a, band.h) == (same.a, same.h) and band.score == pytest.approx(same.score)
    for bad in ((3.0, 1.0), (1.0, 2.0, 3.0), (0.0, 2.0)):
        with pytest.raises(ValueError, match="force"):
            predict_design(IN_RANGE, bad, model=model)


@pytest.mark.slow
def test_cli_pareto_json_and_plot(trained, tmp_path, capsys):
    from surrogate.cli import main
    from surrogate.select import predict_design

    model = str(trained[2] / "models")
    args = ["design", "--a1", "30", "--a2", "25", "--e2", "0.8", "--force", "2", "--model", model]
    assert main([*args, "--min-feasible", "0", "--pareto", "--json", "--plot", str(tmp_path / "f.png")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["front"] and (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
    pick = predict_design(IN_RANGE, 2.0, model=model, min_feasible=0.0)  # the starred pick: at --min-feasible
    assert out["chosen"] == [pick.a, pick.h]
    with pytest.raises(SystemExit):
        main(["design", "--a1", "30", "--a2", "25", "--model", model])  # neither --force nor --force-band
    assert "one of them" in capsys.readouterr().err

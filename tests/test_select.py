"""predict_design on a small trained model: choices, FE verification, sets of objects, bad input."""

import json
import math
import re
from pathlib import Path

import mlflow
import numpy as np
import pandas as pd
import pytest
import torch
from conftest import SMALL_MIN_FEASIBLE

from surrogate import Superquadric
from surrogate.baselines import select_lookup
from surrogate.cli import main
from surrogate.select import (
    DesignChoice,
    NoFeasibleDesign,
    _printed,
    design_inputs,
    load_selector_model,
    predict_design,
)

pytestmark = pytest.mark.slow  # on a trained model

IN_RANGE = {"a1": 30.0, "a2": 25.0, "e2": 0.8}
SMALL_DESIGN = "design --a1 30 --a2 25 --e2 0.8 --force 2 --min-feasible".split() + [str(SMALL_MIN_FEASIBLE)]


@pytest.fixture(scope="module")
def model_dir(trained):
    return str(trained[2] / "models")


def test_choice_is_inside_the_space_at_print_resolution(model_dir):
    c = predict_design(IN_RANGE, 2.0, model=model_dir, top_k=4, min_feasible=SMALL_MIN_FEASIBLE)
    assert isinstance(c, DesignChoice) and c.in_distribution and not c.reasons
    net, meta = load_selector_model(model_dir)
    (a_lo, a_hi), (h_lo, h_hi) = meta["input_ranges"]["design"]["a"], meta["input_ranges"]["design"]["h"]
    assert a_lo <= c.a <= a_hi and h_lo <= c.h <= h_hi
    for v in [c.a, c.h, *c.alternatives.a, *c.alternatives.h]:  # exact decimals on the 0.05 mm grid
        assert abs(v / 0.05 - round(v / 0.05)) < 1e-9 and v == round(v, 2)
    assert c.flank.shape == (64, 2) and 0 <= c.feasible_prob <= 1 and c.quality_std >= 0
    assert list(c.alternatives.columns[:2]) == ["a", "h"] and len(c.alternatives) == 4
    assert (c.alternatives.iloc[0].a, c.alternatives.iloc[0].h) == pytest.approx((c.a, c.h))
    # the search's best beats a brute-force scan of the surrogate at the printable resolution
    a, h = np.meshgrid(np.arange(a_lo, a_hi + 1e-4, 0.05), np.arange(h_lo, h_hi + 1e-4, 0.25), indexing="ij")
    obj = [("o", Superquadric(**IN_RANGE))]
    with torch.no_grad():
        from surrogate.select import _objective

        scan = _objective(
            net,
            torch.tensor(a.ravel(), dtype=torch.float32),
            torch.tensor(h.ravel(), dtype=torch.float32),
            obj,
            [2.0],
            1.0,
            0.9,
            "min",
        )
        mine = _objective(net, torch.tensor([c.a]), torch.tensor([c.h]), obj, [2.0], 1.0, 0.9, "min")
    assert float(mine["objective"][0]) >= float(scan["objective"].max()) - 1e-4
    if float(scan["feasible"].max()) >= 0.9:  # the chance constraint holds where it can
        assert c.feasible_prob >= 0.9


def test_designs_come_out_as_exact_decimals_of_the_print_grid():
    # the search runs in float32, where 268 * 0.05 is 13.400001
    values = torch.tensor([268, 11, 178, 8], dtype=torch.float32) * 0.05
    assert list(_printed(values, 0.05)) == [13.4, 0.55, 8.9, 0.4]
    assert list(_printed(torch.tensor([0.1 * 3]), 0.1)) == [0.3]


def test_with_verify_the_answer_is_the_best_design_the_fe_confirms(model_dir):
    alone = predict_design(IN_RANGE, 2.0, model=model_dir, top_k=2, min_feasible=SMALL_MIN_FEASIBLE)
    try:
        c = predict_design(IN_RANGE, 2.0, model=model_dir, verify=True, top_k=2, min_feasible=SMALL_MIN_FEASIBLE)
    except NoFeasibleDesign as err:  # the toy model's picks may all over-shoot: then it says so
        assert err.fe is not None and (err.fe.status != "ok").all()
        return
    assert c.verified and isinstance(c.fe, pd.DataFrame) and len(c.fe) in (2, 4)
    assert math.isfinite(c.fe.fe_quality.iloc[0]) and set(c.fe.status) <= {"ok", "overshot", "failed"}
    held = c.fe[c.fe.status == "ok"]
    assert c.fe_choice["fe_quality"] == pytest.approx(held.fe_quality.max())
    # the answer (a, h and what is predicted there) is the checked design; the search's own pick beside it
    assert (c.a, c.h) == (c.fe_choice["a"], c.fe_choice["h"])
    assert c.surrogate_pick == {k: getattr(alone, k) for k in ("a", "h", "quality", "feasible_prob")}
    row = c.alternatives[(c.alternatives.a == c.a) & (c.alternatives.h == c.h)].iloc[0]
    assert c.quality == pytest.approx(row.quality) and c.feasible_prob == pytest.approx(row.feasible_prob)


def test_no_answer_above_the_forces_whose_reach_the_data_measured(model_dir, capsys):
    net, meta = load_selector_model(model_dir)
    assert meta["capacity_ceiling"] == pytest.approx(5.0 * 1.5)  # the small plan's top force x its probe
    with pytest.raises(NoFeasibleDesign, match="no feasible design for chips_can at 30 N: .* up to 7.5 N"):
        predict_design("chips_can", 30.0, model=model_dir)
    assert main(["design", "--object", "chips_can", "--force", "30", "--model", model_dir]) == 1
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and err.startswith("surrogate design: no feasible design for chips_can")


def test_no_answer_for_an_in_range_force_that_no_design_in_the_box_reaches(model_dir, capsys):
    from surrogate import FinRayDesign, simulate_grasp

    # A box of thin, sparse ribs: the FE measures every corner's capacity on the object, the most
    # capable (the thickest, densest ribs) included, and the query asks for half as much again.
    box = {"a": [0.4, 0.5], "h": [24.0, 30.0]}
    obj = Superquadric(**IN_RANGE)
    reach = [simulate_grasp(FinRayDesign(a, h), obj, 0.5, probe_force=7.5) for a in box["a"] for h in box["h"]]
    assert all(r.capacity_exact for r in reach)
    force = 1.5 * max(r.capacity for r in reach)
    assert 0.5 <= force <= 5.0  # inside the model's force range
    with pytest.raises(NoFeasibleDesign, match=f"no feasible design for object_0 at {force:g} N") as caught:
        predict_design(obj, force, model=model_dir, design_space=box, verify=True, top_k=3)
    assert caught.value.fe is None or (caught.value.fe.status != "ok").all()
    args = ["design", "--a1", "30", "--a2", "25", "--e2", "0.8", "--force", f"{force}", "--model", model_dir]
    assert main([*args, "--a-range", "0.4", "0.5", "--h-range", "24", "30", "--verify", "--top-k", "3"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no feasible design for object at" in err


def test_the_answer_names_its_model_and_the_search_keeps_torch_threads(model_dir):
    before = torch.get_num_threads()
    c = predict_design(IN_RANGE, 2.0, model=model_dir, threads=1, min_feasible=SMALL_MIN_FEASIBLE)
    assert torch.get_num_threads() == before
    _, meta = load_selector_model(model_dir)
    assert model_dir in c.model and meta["data"]["manifest_hash"] in c.model
    with pytest.raises(ValueError, match="threads = 0"):
        predict_design(IN_RANGE, 2.0, model=model_dir, threads=0)


def test_a_set_of_objects_gets_a_finger_no_worse_in_its_worst_case(model_dir):
    objects = [IN_RANGE, {"a1": 45.0, "a2": 40.0, "e2": 0.3}]
    net, _ = load_selector_model(model_dir)

    def worst(a: float, h: float) -> float:
        # The documented score from the full forward pass: w_G as mean - std over the members,
        # worst over the objects (min_feasible=0 below leaves the constraint out).
        x = design_inputs(
            torch.tensor([a]), torch.tensor([h]), [("o", Superquadric(**o)) for o in objects], [2.0, 2.0]
        ).reshape(-1, 6)
        with torch.no_grad():
            _, s, _ = net.members_physical(x)
        q = s[..., 0].mean(0) - s[..., 0].std(0, unbiased=False)
        return float(q.min())

    both = predict_design(objects, 2.0, model=model_dir, min_feasible=0.0)
    singles = [predict_design(o, 2.0, model=model_dir, min_feasible=0.0) for o in objects]
    assert worst(both.a, both.h) >= max(worst(s.a, s.h) for s in singles) - 1e-4
    assert both.score == pytest.approx(worst(both.a, both.h), abs=1e-4)
    assert both.flank.shape == (2, 64, 2)


def test_out_of_range_queries_warn_and_say_why(model_dir):
    with pytest.warns(UserWarning, match="outside the surrogate's training ranges"):
        c = predict_design("cracker_box", 3.0, model=model_dir, min_feasible=0.0)
    assert not c.in_distribution and any("a2 = 79" in r for r in c.reasons)


@pytest.mark.parametrize(
    "obj, force, word",
    [
        (IN_RANGE, 0.0, "force = 0.0 N"),
        (IN_RANGE, -1.0, "force = -1.0 N"),
        (IN_RANGE, float("nan"), "force = nan"),
        ({"a1": 30.0, "a2": 25.0, "e2": 3.0}, 2.0, "e2 = 3.0"),
        ({"a1": 30.0, "a2": 25.0}, 2.0, "missing"),
        ({"a1": float("nan"), "a2": 25.0, "e2": 1.0}, 2.0, "a1 = nan"),
        ("no_such_object", 2.0, "not in the library"),
        ([], 2.0, "at least one object"),
        ([IN_RANGE, IN_RANGE], [1.0, 2.0, 3.0], "one force or one per object"),
        (42, 2.0, "expected a library name"),
    ],
)
def test_bad_input_raises(model_dir, obj, force, word):
    with pytest.raises(ValueError, match=word):
        predict_design(obj, force, model=model_dir)


def test_bad_options_raise(model_dir):
    with pytest.raises(ValueError, match="aggregate"):
        predict_design(IN_RANGE, 2.0, model=model_dir, aggregate="max")
    with pytest.raises(ValueError, match="min_feasible"):
        predict_design(IN_RANGE, 2.0, model=model_dir, min_feasible=1.5)
    with pytest.raises(ValueError, match="design_space"):
        predict_design(IN_RANGE, 2.0, model=model_dir, design_space={"a": [2.0, 5.0], "h": [4.0, 16.0]})
    with pytest.raises(ValueError, match="tolerance"):
        predict_design(IN_RANGE, 2.0, model=model_dir, tolerance=(-0.05, 0.5))
    with pytest.raises(ValueError, match="tolerance"):
        predict_design(IN_RANGE, 2.0, model=model_dir, tolerance=0.05)


def test_the_model_can_come_from_the_mlflow_registry_without_running_its_code(trained, monkeypatch):
    import mlflow

    cfg, _, tmp = trained
    mlflow.set_tracking_uri(cfg["mlflow"]["tracking_uri"])
    name = cfg["mlflow"]["registered_model"]

    def no_code(*args, **kwargs):
        raise AssertionError("the pyfunc flavour runs the logged model's code")

    monkeypatch.setattr(mlflow.pyfunc, "load_model", no_code)  # the weights-only file is loaded instead
    c = predict_design(IN_RANGE, 2.0, model=f"models:/{name}/latest", min_feasible=0.0)
    d = predict_design(IN_RANGE, 2.0, model=str(tmp / "models"), min_feasible=0.0)
    assert (c.a, c.h) == (d.a, d.h) and c.quality == pytest.approx(d.quality, abs=1e-6)
    assert c.model.startswith(f"models:/{name}/latest (version 1), trained on ")


def test_lookup_picks_the_stored_best_design_of_the_nearest_object():
    stored = pd.DataFrame(
        {
            "a": [0.5, 0.8, 0.5, 0.8],
            "h": [10.0, 10.0, 10.0, 10.0],
            "F": [2.0] * 4,
            "a1": [30.0, 30.0, 45.0, 45.0],
            "a2": [25.0, 25.0, 40.0, 40.0],
            "e2": [0.8, 0.8, 0.3, 0.3],
            "quality": [0.70, 0.72, 0.75, 0.71],
        }
    )
    r = select_lookup(IN_RANGE, 2.0, stored, sigma=1.0)
    assert (r["a"], r["h"]) == (0.8, 10.0) and r["Q"] == 0.0 and r["known"]
    far = select_lookup({"a1": 44.0, "a2": 41.0, "e2": 0.3}, 3.0, stored, sigma=1.0)
    assert (far["a"], far["h"]) == (0.5, 10.0) and not far["known"]


def test_cli_design_json(model_dir, capsys):
    assert main([*SMALL_DESIGN, "--model", model_dir, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["in_distribution"] and 0.4 <= out["a"] <= 1.6 and len(out["alternatives"]) == 5
    # the example: `surrogate design --object pringles --force 3` (the YCB chips can)
    assert (
        main(["design", "--object", "pringles", "--force", "3", "--model", model_dir, "--min-feasible", "0", "--json"])
        == 0
    )
    assert json.loads(capsys.readouterr().out)["object"] == "chips_can"


def test_cli_design_says_when_the_choice_is_near_the_edge_of_collapse(model_dir, capsys):
    assert main([*SMALL_DESIGN, "--model", model_dir]) == 0
    out = capsys.readouterr().out
    p = float(out.split("P(feasible) ")[1].split(",")[0])
    assert out.startswith("object at 2 N: print a = ")
    assert ("near the edge of collapse" in out) == (p < 0.99)
    if p < 0.99:
        # the printed P(feasible) is rounded to 3 places, the odds from the unrounded one
        odds = re.search(r"about (\d+)% odds of over-shooting", out)
        assert odds and abs(int(odds.group(1)) - 100 * (1 - p)) <= 1


def test_a_model_whose_data_another_fe_revision_made_is_refused(model_dir, monkeypatch):
    """By the design queries (every load_selector_model) and so by evaluate and the CLI."""
    import surrogate.selector_model as selector_model
    from surrogate.cli import main

    _, meta = load_selector_model(model_dir)  # trained on this solver's data: accepted
    plan, _, trained = meta["data"]["manifest_hash"].rpartition("-")
    stale = dict(meta, data=dict(meta["data"], manifest_hash=f"{plan}-0123456789abcdef"))
    with pytest.raises(ValueError, match=f"physics hash 0123456789abcdef, .* give {trained}: its data came"):
        selector_model.refuse_stale_model(stale)
    # The model as it is, under an FE whose physics hash has moved on (a later revision):
    monkeypatch.setattr(selector_model, "physics_hash", lambda *physics: "fedcba9876543210")
    refused = f"physics hash {trained}, .* give fedcba9876543210: its data came from another solver"
    with pytest.raises(ValueError, match=refused):
        predict_design({"a1": 30.0, "a2": 25.0, "e2": 0.8}, 2.0, model=model_dir)
    with pytest.raises(SystemExit) as done:
        main([*SMALL_DESIGN, "--model", model_dir])
    assert done.value.code == 2


def test_evaluate_scores_each_selector_against_the_fe_and_names_the_model_that_chose(trained, tmp_path):
    import copy

    from surrogate.evaluate import evaluate
    from surrogate.report import Sources, results_page

    cfg = copy.deepcopy(trained[0])
    cfg["evaluate"] |= {"n_queries": 1, "fe_grid": 3, "n_jobs": 1, "verify_top_k": 2}
    cfg["generate"]["grid"] = {"a": [0.8], "h": [10.0], "F": [1.0, 2.0]}  # the lookup's store: a trace per object
    cfg["paths"] |= {k: str(tmp_path / k) for k in ("reports", "optimum", "lookup")}
    cfg["mlflow"]["tracking_uri"] = f"sqlite:///{tmp_path / 'mlflow.db'}"  # the training run's stays as it was
    uri_before = mlflow.get_tracking_uri()
    summary = evaluate(cfg)
    assert mlflow.get_tracking_uri() == uri_before  # logged through a client: the process's settings kept
    client = mlflow.MlflowClient(cfg["mlflow"]["tracking_uri"])
    experiment = client.get_experiment_by_name(cfg["mlflow"]["experiment"])
    (run,) = client.search_runs([experiment.experiment_id])
    assert run.data.tags["role"] == "evaluate" and run.info.status == "FINISHED"
    assert run.data.metrics["select/surrogate/median_regret"] == pytest.approx(summary["surrogate"]["median_regret"])
    assert {a.path for a in client.list_artifacts(run.info.run_id)} == {"selection.json", "selection_maps.png"}
    written = json.loads((tmp_path / "reports" / "selection.json").read_text())
    assert written["summary"] == json.loads(json.dumps(summary)) and summary["n_queries"] == 1
    assert set(written["queries"][0]["selectors"]) == {"surrogate", "surrogate_verified", "lookup", "knn"}
    for pick in written["queries"][0]["selectors"].values():  # below 0 where one beats the coarse grid's best
        assert math.isfinite(pick["regret"]) and pick["regret"] <= 1.0
        assert pick["status"] in ("ok", "overshot", "failed", "no design")
    model = cfg["paths"]["models"]
    run = json.loads((Path(model) / "metadata.json").read_text())["mlflow_run_id"]
    assert written["model_runs"] == {model: run} and run
    page = results_page(Sources(tmp_path / "bench", tmp_path / "reports", tmp_path / "no-dataset"))
    assert "`predict_design` (the surrogate alone)" in page and "**Stale:**" not in page

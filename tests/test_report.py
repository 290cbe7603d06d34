"""The generated pages are drawn from the JSON figures on disk, and name the command for any that is missing."""

import json

import pytest

from surrogate.report import BEGIN, END, Sources, headline_table, main, physics_page, results_page, with_headline
from surrogate.simulate import FE_REVISION

FE = {
    "n": 8,
    "seed": 0,
    "median_ratio": 0.93,
    "cantilever_median_ms": 2.5,
    "models": {
        "refined": {
            "median_ms": 27.25,
            "mean_ms": 60.0,
            "min_ms": 12.0,
            "max_ms": 300.0,
            "evaluations_median": 41,
            "ok": 0.75,
            "overshot": 0.25,
            "failed": 0.0,
        }
    },
}


def _selection() -> dict:
    summary = {
        "surrogate": {"median_regret": 0.006, "p95_regret": 0.014, "mean_regret": 0.0062, "median_latency_ms": 20.2},
        "surrogate_verified": {
            "median_regret": 0.0045,
            "p95_regret": 0.012,
            "mean_regret": 0.0054,
            "median_time_s": 0.3,
        },
        "lookup": {"median_regret": 0.03, "p95_regret": 1.0, "mean_regret": 0.39},
        "knn": {"median_regret": 0.025, "p95_regret": 1.0, "mean_regret": 0.19},
        "fe": {"median_brute_force_s": 54.7},
        "lookup_over_surrogate_mean_regret": 62.0,
        "lookup_over_surrogate_verified_mean_regret": 71.3,
        "n_queries": 2,
    }
    ok = {"status": "ok", "regret": 0.01}
    queries = [
        {"selectors": {"surrogate": ok, "surrogate_verified": ok, "lookup": {"status": "overshot"}, "knn": ok}},
        {"selectors": {"surrogate": ok, "surrogate_verified": ok, "lookup": {"status": "overshot"}, "knn": ok}},
    ]
    return {"summary": summary, "queries": queries}


def test_the_physics_page_carries_the_benchmark_figures_and_names_the_missing_ones(tmp_path):
    (tmp_path / "fe.json").write_text(json.dumps(FE))
    page = physics_page(tmp_path)
    assert "| refined | 27.2 | 60.0 | 41 | 75.00% | 25.00% | 0.00% |" in page
    assert "refined / classic: 0.93" in page
    assert "Not run yet: `python benchmarks/continuum.py`" in page


def test_the_physics_page_tables_the_surrogate_on_either_side_of_the_old_box(tmp_path):
    part = {
        "flank_rmse_rel": 0.0112,
        "quality_mae": 0.00158,
        "feasible_acc": 0.9919,
        "capacity_rmse_rel": 0.031,
        "n": 3568,
    }
    wide = part | {"quality_mae": 0.00236, "n": 4376}
    data = {"experiment": "tpu95a", "h": 16.0, "parts": {"h <= 16 mm": part, "h > 16 mm": wide}}
    (tmp_path / "metrics_by_box.json").write_text(json.dumps(data))
    page = physics_page(tmp_path)
    assert "| metric | h <= 16 mm | h > 16 mm |" in page
    assert "| w_G MAE | 0.00158 | 0.00236 |" in page
    assert "| rows | 3568 | 4376 |" in page


def test_the_results_page_and_headline_come_from_the_reports(tmp_path):
    bench, experiment = tmp_path / "bench", tmp_path / "tpu95a"
    bench.mkdir()
    experiment.mkdir()
    (bench / "fe.json").write_text(json.dumps(FE))  # no FE revision recorded: stale
    (experiment / "selection.json").write_text(json.dumps(_selection() | {"fe_revision": FE_REVISION}))
    src = Sources(bench, experiment, tmp_path / "no-dataset")
    page = results_page(src)
    assert "| the paper's lookup (Eq. 4 + Algorithm 1) | 3.00% | 100.00% | 39.00% | 2 |  |" in page
    assert "| `predict_design` (the surrogate alone) | 0.60% | 1.40% | 0.62% | 0 | 20.2 ms |" in page
    assert "| refined | 27.2 ms | 12.0-300 | 60.0 ms | 41 | 0.00% |" in page
    # every figure without its file says which command writes it
    assert "Not run yet: `python train.py +experiment=tpu95a` writes" in page
    assert "Not run yet: `python benchmarks/generate.py` writes" in page
    headline = headline_table(src)
    regret = f"0.60% / 1.40% (3.00% / 100.00%) <!-- FE revision {FE_REVISION} -->"
    assert f"| design regret, median / 95th pct (the paper's lookup) | {regret} |" in headline
    stale = f"measured on an unrecorded earlier FE than this code's (revision {FE_REVISION})"
    row = f"| one FE case (one force), median | 27.2 ms (stale: {stale}) <!-- FE revision unrecorded --> |"
    assert row in headline
    assert f"**Stale:** {stale}; `python benchmarks/fe.py` measures them again." in page
    assert page.count("**Stale:**") == 1  # the selection's figures stand
    (bench / "fe.json").write_text(json.dumps(FE | {"fe_revision": FE_REVISION - 1}))
    assert f"27.2 ms (stale: measured on revision {FE_REVISION - 1}, an earlier FE" in headline_table(src)
    (bench / "fe.json").write_text(json.dumps(FE | {"fe_revision": FE_REVISION}))
    row = f"| one FE case (one force), median | 27.2 ms <!-- FE revision {FE_REVISION} --> | `python benchmarks/fe.py`"
    assert row in headline_table(src)
    assert "(not run yet: `python benchmarks/design_selection.py`)" in headline


def test_the_active_curve_is_tabled_per_plan_and_budget(tmp_path):
    point = {"n_cases": 512, "rows": 8192, "median_regret": 0.01, "p95_regret": 0.03, "collapses": 1, "no_answer": 0}
    point |= {"capacity_rmse_rel": 0.09, "flank_rmse_rel": 0.02}
    curve = {"queries": 24, "recipe": {"steps": 1000}, "forces_per_case": 16, "sobol": [point]}
    curve["active"] = [point | {"n_cases": 2000, "rows": 32000}]
    curve["final"] = {"tpu95a": point | {"n_cases": 4096, "rows": 32768}}
    (tmp_path / "active_curve.json").write_text(json.dumps(curve))
    page = results_page(Sources(tmp_path, tmp_path / "x", tmp_path / "y"))
    assert "| Sobol | 512 | 8192 | 1.00% | 3.00% | 1 | 0 | 0.090 | 2.00% |" in page
    assert "| active | 2000 | 32000 | 1.00% |" in page and "| `models/tpu95a` | 4096 | 32768 |" in page
    assert "each with its rows at 16 forces" in page


def _main_args(tmp_path, readme_text: str) -> tuple[list[str], object, object]:
    """main's arguments for a folder with fe.json (this FE revision) and a README of readme_text:
    (the arguments, the benchmarks' folder, the README)."""
    bench = tmp_path / "bench"
    bench.mkdir()
    (bench / "fe.json").write_text(json.dumps(FE | {"fe_revision": FE_REVISION}))
    readme = tmp_path / "README.md"
    readme.write_text(readme_text)
    args = ["--reports", str(bench), "--experiment", str(tmp_path / "x"), "--dataset", str(tmp_path / "y")]
    return args + ["--docs", str(tmp_path / "docs"), "--readme", str(readme)], bench, readme


def test_main_redraws_the_pages_and_only_the_readme_block(tmp_path):
    args, bench, readme = _main_args(tmp_path, f"# title\n\nbefore\n\n{BEGIN}\nstale table\n{END}\n\nafter\n")
    assert main(args) == 0
    text = readme.read_text()
    assert "stale table" not in text and text.startswith("# title\n\nbefore\n\n") and text.endswith("\n\nafter\n")
    assert f"| one FE case (one force), median | 27.2 ms <!-- FE revision {FE_REVISION} --> |" in text
    assert (tmp_path / "docs" / "physics.md").read_text() == physics_page(bench)
    first = text
    assert main(args) == 0 and readme.read_text() == first  # redrawing changes nothing


def test_a_readme_without_the_markers_is_refused():
    with pytest.raises(ValueError, match="no headline markers"):
        with_headline("# a README\n", "| table |")


def test_the_search_settings_are_tabled_with_the_queries_they_were_tuned_on(tmp_path):
    row = {"model": "models/tpu95a", "grid": 15, "refine_steps": 8, "median_regret": 0.004, "p95_regret": 0.0114}
    row |= {"mean_regret": 0.0047, "collapses": 0}
    data = {"queries": "reports/tpu95a/selection_val.json", "n_queries": 24, "results": [row, row | {"grid": 29}]}
    (tmp_path / "search_settings.json").write_text(json.dumps(data))
    page = results_page(Sources(tmp_path, tmp_path / "x", tmp_path / "y"))
    assert "| `models/tpu95a` | 15 | 8 | 0.40% | 1.14% | 0.47% | 0 |" in page
    assert "| `models/tpu95a` | 29 | 8 |" in page
    assert "24 validation queries (`reports/tpu95a/selection_val.json`" in page


def test_the_feasibility_threshold_is_tabled_with_its_pooled_draws(tmp_path):
    row = {"model": "models/tpu95a", "min_feasible": 0.9, "median_regret": 0.0069, "p95_regret": 0.0176}
    row |= {"mean_regret": 0.0485, "collapses": 2, "no_answer": 0}
    draws = ["reports/tpu95a/selection_val.json", "reports/tpu95a_val/seed7/selection_val.json"]
    data = {"queries": draws, "n_queries": 72, "results": [row, row | {"min_feasible": 0.95, "collapses": 1}]}
    (tmp_path / "min_feasible.json").write_text(json.dumps(data))
    page = results_page(Sources(tmp_path, tmp_path / "x", tmp_path / "y"))
    assert "## The feasibility threshold" in page
    assert "| `models/tpu95a` | 0.9 | 0.69% | 1.76% | 4.85% | 2 | 0 |" in page
    assert "| `models/tpu95a` | 0.95 | 0.69% | 1.76% | 4.85% | 1 | 0 |" in page
    assert "72 validation queries, the draws `reports/tpu95a/selection_val.json`, `reports/tpu95a_val/seed7/" in page


def test_a_band_choice_that_over_shoots_under_the_fe_is_named(tmp_path):
    summary = {"n_queries": 2, "median_hv_ratio": 0.998, "min_hv_ratio": 0.99, "median_latency_ms": 60.0}
    summary |= {"constraints_met": "2 of 2", "median_band_shortfall": 0.01}
    band = {"a": 0.4, "h": 10.3, "fe_statuses": ["ok", "overshot"], "shortfall": 1.0}
    queries = [{"query": {"name": "held-out 0"}, "band": band}]
    queries.append({"query": {"name": "held-out 1"}, "band": band | {"fe_statuses": ["ok", "ok"], "shortfall": 0.01}})
    (tmp_path / "pareto.json").write_text(json.dumps({"summary": summary, "queries": queries}))
    page = results_page(Sources(tmp_path, tmp_path / "x", tmp_path / "y"))
    assert "| force band: the choice's FE worst-case w_G short of the grid's best | 1.00% | 100.00% |" in page
    assert "over-shoot at a force of their band under the FE: 1 (held-out 0 at (0.4, 10.3) mm)" in page


def test_the_fit_steps_are_tabled_with_their_time_and_metrics(tmp_path):
    row = {"steps": 2000, "epochs": 24, "fit_s": 131.6, "flank_rmse_rel": 0.0201, "quality_mae": 0.00204}
    row |= {"feasible_acc": 0.9871, "capacity_rmse_rel": 0.0655}
    data = {"experiment": "tpu95a", "rows": [row], "fe_revision": FE_REVISION}
    (tmp_path / "fit_steps.json").write_text(json.dumps(data))
    page = results_page(Sources(tmp_path, tmp_path / "x", tmp_path / "y"))
    assert "| 2000 | 24 | 132 s | 2.01% | 0.0020 | 98.71% | 0.066 |" in page


def test_the_fit_steps_over_seeds_are_tabled_as_median_and_range(tmp_path):
    metrics = ("flank_rmse_rel", "quality_mae", "feasible_acc", "capacity_rmse_rel")
    runs = [(0, 24, 131.6, 0.0201, 0.00204, 0.9871, 0.0655), (1, 25, 140.2, 0.0190, 0.00210, 0.9880, 0.0601)]
    runs.append((2, 24, 128.0, 0.0212, 0.00199, 0.9869, 0.0622))
    rows = [{"steps": 2000, "seed": s, "epochs": e, "fit_s": t} | dict(zip(metrics, m)) for s, e, t, *m in runs]
    data = {"experiment": "tpu95a", "rows": rows, "fe_revision": FE_REVISION}
    (tmp_path / "fit_steps.json").write_text(json.dumps(data))
    page = results_page(Sources(tmp_path, tmp_path / "x", tmp_path / "y"))
    assert "once for each of 3 seeds" in page
    cells = "| 2000 | 24 [24, 25] | 132 s [128 s, 140 s] | 2.01% [1.90%, 2.12%] | 0.0020 [0.0020, 0.0021] |"
    assert cells + " 98.71% [98.69%, 98.80%] | 0.062 [0.060, 0.066] |" in page


def test_the_regret_over_seeds_is_tabled_per_seed_with_the_median(tmp_path):
    metrics = ("flank_rmse_rel", "quality_mae", "feasible_acc", "capacity_rmse_rel")
    fits = [
        (0, 0.0151, 0.0016, 0.9913, 0.0560, 0.0058, 0.0167, 0),
        (1, 0.0149, 0.0016, 0.9905, 0.0555, 0.0045, 0.0113, 1),
    ]
    fits.append((2, 0.0151, 0.0016, 0.9887, 0.0568, 0.0047, 0.0100, 0))
    rows = [
        {"seed": s, **dict(zip(metrics, m)), "test": {"median_regret": r, "p95_regret": p, "collapses": c}}
        for s, *m, r, p, c in fits
    ]
    data = {"experiment": "tpu95a", "queries": {"test": 24}, "rows": rows, "fe_revision": FE_REVISION}
    (tmp_path / "selection_seeds.json").write_text(json.dumps(data))
    page = results_page(Sources(tmp_path, tmp_path / "x", tmp_path / "y"))
    assert (
        "| fit | flank RMSE / max deflection | w_G MAE | feasible accuracy | capacity RMSE (log) | test queries (24)"
        in page
    )
    assert "| seed 1 | 1.49% | 0.0016 | 99.05% | 0.056 | 0.45% / 1.13%, 1 |" in page
    assert "| median over the seeds | 1.51% | 0.0016 | 99.05% | 0.056 | 0.47% / 1.13%, 1 in all |" in page


def test_the_recipe_against_the_base_is_tabled_per_code_and_threshold(tmp_path):
    metrics = {"flank_rmse_rel": 0.0151, "quality_mae": 0.0016, "feasible_acc": 0.9913, "capacity_rmse_rel": 0.056}

    def fit(seed, r):
        return {"seed": seed, **metrics, "test": {"median_regret": r, "p95_regret": 0.014, "collapses": 0}}

    pooled = {"median_regret": 0.0052, "p95_regret": 0.0155, "mean_regret": 0.0062, "collapses": 1, "choices": 144}
    codes = {"head": {"0.95": [fit(0, 0.0053), fit(1, 0.0050)]}, "base": {"0.95": [fit(0, 0.0054), fit(1, 0.0062)]}}
    diff = {"median": {"value": 0.0004, "interval_90": [-0.0006, 0.0012]}, "p95": {"value": -0.0005}}
    diff["p95"]["interval_90"] = [-0.0026, 0.0068]
    data = {"experiment": "tpu95a", "base": "7e10fe0 Pages redrawn", "queries": {"test": 24}, "codes": codes}
    data |= {"pooled": {"head": {"0.95": pooled}, "base": {"0.95": pooled}}, "difference": {"0.95": diff}}
    (tmp_path / "recipe_regret.json").write_text(json.dumps(data | {"fe_revision": FE_REVISION}))
    page = results_page(Sources(tmp_path, tmp_path / "x", tmp_path / "y"))
    assert "against the base commit `7e10fe0`: each trained" in page
    assert (
        "| this code | 0.95 | 1.51% | 0.0016 | 99.13% | 0.056 | 0.52% / 1.40%, 0 in all | 0.52% / 1.55% / 0.62%, 1 |"
        in page
    )
    assert "| `7e10fe0` | 0.95 | 1.51% | 0.0016 | 99.13% | 0.056 | 0.58% / 1.40%, 0 in all |" in page
    assert "pooled regret less the base's: median +0.04 pt (90% interval -0.06 to +0.12), 95th percentile -0.05" in page


def test_the_denormals_figures_are_tabled_kept_against_flushed(tmp_path):
    data = {"experiment": "tpu95a", "fit_step_ms": {"kept": 40.16, "flushed": 31.83}, "fold_epochs": 25}
    data |= {"fold_s": {"kept": 44.21, "flushed": 23.77}, "fe_revision": FE_REVISION}
    (tmp_path / "fit_denormals.json").write_text(json.dumps(data))
    page = results_page(Sources(tmp_path, tmp_path / "x", tmp_path / "y"))
    assert "| fit step, from the trained weights (median of runs) | 40.2 ms | 31.8 ms |" in page
    assert "| one calibration fold, 25 epochs, one thread | 44.2 s | 23.8 s |" in page


def test_the_speedup_against_the_base_commit_is_tabled_and_headlined_as_ratios(tmp_path):
    fe = {
        "base": {"median_ms": 40.0, "mean_ms": 100.0, "failed": 0.0},
        "head": {"median_ms": 14.0, "mean_ms": 25.0, "failed": 0.0},
    }
    gen = {"base": {"rows_per_s": 20.0, "cases_per_s": 20.0, "rows_per_case": 1.0}}
    gen["head"] = {"rows_per_s": 200.0, "cases_per_s": 25.0, "rows_per_case": 8.0}
    data = {"base": "2276616 one case a row", "cases": 128, "passes": 3, "gen_cases": 192, "rounds": 2}
    data |= {"fe": fe, "generate": gen, "cantilever_ms": {"base": 2.5, "head": 1.2}, "fe_revision": FE_REVISION}
    (tmp_path / "speedup.json").write_text(json.dumps(data))
    src = Sources(tmp_path, tmp_path / "x", tmp_path / "y")
    page = results_page(src)
    assert "| base `2276616` | 40.0 ms | 100.0 ms | 0.00% | 20.0 | 20.0 | 1 | 2.50 ms |" in page
    assert "| this code | 14.0 ms | 25.0 ms | 0.00% | 200.0 | 25.0 | 8 | 1.20 ms |" in page
    assert "the FE case's median x0.35 and mean x0.25, the dataset's rows/s x10.0" in page
    assert "FE case median, dataset rows/s | x0.35, x10.0 <!--" in headline_table(src)


def test_a_fresh_train_against_a_base_commit_is_tabled_beside_it(tmp_path):
    head = {"commit": "a" * 40, "machine_cores": 2, "total_s": 270.0, "steps_s": {"environment (make env)": 10.0}}
    head["steps_s"] |= {"train: generate": 70.0, "train: calibrate": 190.0}
    base = {"commit": "2276616" + "0" * 33, "machine_cores": 2, "total_s": 1080.0}
    base["steps_s"] = {"environment (make env)": 20.0, "train: generate": 560.0, "train: fit": 500.0}
    data = head | {"against": base, "fe_revision": FE_REVISION}
    (tmp_path / "fresh_train.json").write_text(json.dumps(data))
    page = results_page(Sources(tmp_path, tmp_path / "x", tmp_path / "y"))
    assert "the base commit `2276616`'s own `make train` took 18.0 min: this code takes x0.25 of it." in page
    assert "| part | `aaaaaaa` | `2276616` |" in page
    assert "| train: calibrate | 190 s |  |" in page
    assert "| train: fit |  | 500 s |" in page
    assert "| in all | 4.5 min | 18.0 min |" in page


def test_the_design_choices_table_says_where_predict_design_gave_no_answer(tmp_path):
    choice = {"object": "chips_can", "F": 2.0, "a": 0.75, "h": 12.1, "quality": 0.91, "feasible_prob": 0.995}
    choice |= {"in_distribution": True, "bounds": []}
    refusal = {"object": "cracker_box", "F": 1.0, "no_answer": "no design in the box reaches P(feasible) >= 0.9"}
    counts = {"a low": 0, "a high": 0, "h low": 0, "h high": 0, "no answer": 1, "total": 2}
    data = {"model": "models/tpu95a", "box": {"a": [0.4, 1.6], "h": [4, 30]}, "rows": [choice, refusal]}
    (tmp_path / "design_choices.json").write_text(json.dumps(data | {"counts": counts, "fe_revision": FE_REVISION}))
    page = physics_page(tmp_path)
    assert "| chips_can | 2 | 0.75 | 12.10 | 0.910 | 0.995 | yes |  |" in page
    assert "| cracker_box | 1 | no answer |" in page
    assert "- cracker_box at 1 N: no design in the box reaches P(feasible) >= 0.9" in page


def test_a_section_whose_json_is_gone_keeps_its_last_drawing_and_says_whether_it_stands(tmp_path):
    (tmp_path / "fe.json").write_text(json.dumps(FE | {"fe_revision": FE_REVISION}))
    drawn = physics_page(tmp_path)
    assert f"<!-- drawn from {(tmp_path / 'fe.json').as_posix()}, FE revision {FE_REVISION} -->" in drawn
    (tmp_path / "fe.json").unlink()
    kept = physics_page(tmp_path, drawn)
    assert "| refined | 27.2 | 60.0 | 41 | 75.00% | 25.00% | 0.00% |" in kept
    assert f"**Kept from the last drawing:** {tmp_path / 'fe.json'} is not on this machine; its figures stand" in kept
    assert physics_page(tmp_path, kept) == kept  # kept again: one note, the same figures
    # drawn from an earlier FE: kept, and said to be stale
    older = drawn.replace(f"FE revision {FE_REVISION} -->", f"FE revision {FE_REVISION - 1} -->")
    assert f"measured on revision {FE_REVISION - 1}, an earlier FE than this code's" in physics_page(tmp_path, older)
    # a drawing that did not record its revision (the pages before the hidden lines)
    unmarked = physics_page(tmp_path, "\n".join(ln for ln in drawn.splitlines() if not ln.startswith("<!--")))
    assert "that drawing did not record the FE revision of its figures; `python benchmarks/fe.py`" in unmarked
    # nothing to keep: the command that writes it
    assert "Not run yet: `python benchmarks/fe.py` writes" in physics_page(tmp_path, "")
    assert "Not run yet: `python benchmarks/fe.py` writes" in physics_page(tmp_path, physics_page(tmp_path, ""))


def test_main_keeps_the_readme_rows_of_a_file_that_is_gone(tmp_path):
    args, bench, readme = _main_args(tmp_path, f"# title\n\n{BEGIN}\n{END}\n")
    assert main(args) == 0
    (bench / "fe.json").unlink()
    assert main(args) == 0
    kept = f"27.2 ms (kept: {bench / 'fe.json'} is not here) <!-- FE revision {FE_REVISION} -->"
    assert f"| one FE case (one force), median | {kept} |" in readme.read_text()
    assert "| refined | 27.2 ms | 12.0-300 | 60.0 ms | 41 | 0.00% |" in (tmp_path / "docs" / "results.md").read_text()
    first = readme.read_text()
    assert main(args) == 0 and readme.read_text() == first  # kept again: the same
    # a row drawn on an earlier FE is kept as stale; one whose revision was not recorded says so
    readme.write_text(first.replace(f"<!-- FE revision {FE_REVISION} -->", f"<!-- FE revision {FE_REVISION - 1} -->"))
    assert main(args) == 0
    assert f"27.2 ms (stale, kept: measured on FE revision {FE_REVISION - 1}, {bench / 'fe.json'}" in readme.read_text()
    readme.write_text(first.replace(f" <!-- FE revision {FE_REVISION} -->", ""))
    assert main(args) == 0
    assert "27.2 ms (kept: " in readme.read_text() and "and its FE revision was not recorded)" in readme.read_text()


def test_kept_figures_that_do_not_come_from_the_press_stand_whatever_the_revision(tmp_path):
    title = "## The frame against a plane-stress continuum of the finger"
    continuum = f"{title}\n\n`python benchmarks/continuum.py`\n\n| worst | 1.30% |\n"
    page = physics_page(tmp_path, continuum)
    assert "continuum.json is not on this machine; its figures do not come from the press, and stand" in page
    assert "| worst | 1.30% |" in page


def test_figures_drawn_from_a_model_trained_again_since_are_marked_stale_and_stay_so_when_kept(tmp_path):
    model, bench, experiment = tmp_path / "models" / "tpu95a", tmp_path / "bench", tmp_path / "tpu95a"
    for folder in (model, bench, experiment):
        folder.mkdir(parents=True)
    (model / "metadata.json").write_text(json.dumps({"mlflow_run_id": "run-a"}))
    selection = _selection() | {"model_runs": {model.as_posix(): "run-a"}, "fe_revision": FE_REVISION}
    (experiment / "selection.json").write_text(json.dumps(selection))
    src = Sources(bench, experiment, tmp_path / "no-dataset")
    assert "**Stale:**" not in results_page(src)  # the model that drew them is the one there
    (model / "metadata.json").write_text(json.dumps({"mlflow_run_id": "run-b"}))
    stale = f"drawn from an earlier training of `{model.as_posix()}` than the one there now"
    page = results_page(src)
    assert f"**Stale:** {stale}; `python -m surrogate.evaluate +experiment=tpu95a` measures them again." in page
    headline = headline_table(src)
    assert f"0.60% / 1.40% (3.00% / 100.00%) (stale: {stale}) <!-- FE revision {FE_REVISION} -->" in headline
    # the file gone, the figures kept: still said to be stale, on the page and in the README's table
    (experiment / "selection.json").unlink()
    kept = results_page(src, page)
    assert "**Kept from the last drawing:**" in kept and f"**Stale:** {stale};" in kept
    assert results_page(src, kept) == kept
    row = headline_table(src, headline)
    assert "(stale, kept: its model was trained again or with other settings, " in row
    assert headline_table(src, row) == row
    # a model folder not on this machine tells nothing: no mark
    (experiment / "selection.json").write_text(json.dumps(selection | {"model_runs": {"models/elsewhere": "run-a"}}))
    assert "**Stale:**" not in results_page(src)


def test_metrics_of_a_run_with_another_recipe_than_the_config_are_marked_stale(tmp_path):
    import yaml

    from surrogate.jobs import compose_config

    experiment = tmp_path / "tpu95a"
    experiment.mkdir()
    cfg = compose_config("+experiment=tpu95a", "train.progress=false")
    metrics = {"test/flank_rmse_rel": 0.0151, "test/feasible_acc": 0.9913, "fe_revision": FE_REVISION}
    metrics |= {"fit/epochs": 63, "fit/best_epoch": 60, "capacity_scale": 1.38, "capacity_scale_val": 1.2}
    (experiment / "metrics.json").write_text(json.dumps(metrics))
    (experiment / "config.yaml").write_text(yaml.safe_dump(cfg))
    src = Sources(tmp_path / "bench", experiment, tmp_path / "no-dataset")
    assert "**Stale:**" not in results_page(src)  # the config's own recipe (progress bars aside)
    cfg["train"]["steps"] = 1000
    (experiment / "config.yaml").write_text(yaml.safe_dump(cfg))
    note = f"trained with other `train` settings ({(experiment / 'config.yaml').as_posix()}) than this code's config of"
    assert f"**Stale:** {note} `tpu95a`; `python train.py +experiment=tpu95a` measures them again." in results_page(src)
    assert f"1.51% (stale: {note} `tpu95a`)" in headline_table(src)

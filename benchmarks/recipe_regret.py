"""Selection regret of this code's training recipe against an earlier commit's, over seeds, on one machine.

    python benchmarks/recipe_regret.py [--base 7e10fe0] [--seeds 0 1 2] [--min-feasible 0.9 0.95]

Run `python -m surrogate.evaluate +experiment=tpu95a` and the same with `evaluate.split=val` first:
their held-out queries and FE optima (reports/tpu95a/selection.json, selection_val.json) are the
ones scored here, by both codes. One fit's regret on 24 queries moves with its seed, and with the
CPU's arithmetic, which gives other weights on another CPU; so two recipes are compared over seeds,
trained and scored on the same machine, at the same feasibility thresholds.

- This code: tpu95a trained once for each seed, as selection_seeds.py trains it (into
  models/tpu95a_seeds/S, kept when the same fit), scored by this code.
- The base: a git worktree at --base (the default, 7e10fe0, is the first model on FE revision 6,
  whose fit on the CPU it was trained on gave 0.48% / 1.17% on the test queries), this project's
  tpu95a dataset copied into it, its own train.py run once for each seed, and each model scored by
  the base's own code in the worktree. The base's models are kept in models/recipe_base/HASH/S,
  with the dataset's manifest hash they were trained on, for the next run.

Both codes' models are scored by the same lines (predict_design at each --min-feasible, the other
settings each code's defaults; the base's default was 0.9, this code's is 0.95), each choice
simulated by the FE, a refusal counted as regret 1. Prints, for each threshold and code, each seed's
regrets and the regret pooled over every seed's choices on both splits; then this code's pooled
median and 95th percentile less the base's, with a 90% interval from resampling the queries (both
codes and all seeds keep each drawn query). Writes reports/benchmarks/recipe_regret.json.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from _cases import write_figures
from _regrets import regret_summary
from _worktree import ROOT, checked_out, commit_of, tree_env
from selection_seeds import SPLITS, fit_row, held_out_queries, seed_model

from surrogate.training_record import manifest_hash

BASE = "7e10fe0"  # the first model on FE revision 6: 0.48% / 1.17% on the test queries where it was trained
KEPT = Path("models/recipe_base")
EXPERIMENT, DATASET = "tpu95a", Path("data/fe/tpu95a")

# Each model's choices and their FE results at each threshold, by the code on the path: the same
# lines for both codes (a refusal counted as regret 1, as _regrets.py counts it)
SCORE = """
import json, sys, warnings
from surrogate import FinRayDesign, Superquadric, simulate_grasp
from surrogate.evaluate import regret
from surrogate.model_files import load_model
from surrogate.queries import physics
from surrogate.select import NoFeasibleDesign, predict_design
model, queries, levels = sys.argv[1], json.loads(open(sys.argv[2]).read()), json.loads(sys.argv[3])
material, geometry, grasp = physics(load_model(model)[1])
out = {}
for level in levels:
    out[str(level)] = {}
    for split, qs in queries.items():
        regrets, statuses = [], []
        for q in qs:
            obj = Superquadric(q["query"]["a1"], q["query"]["a2"], q["query"]["e2"])
            F, best = q["query"]["F"], q["fe_optimum"]["quality"]
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", UserWarning)
                    c = predict_design(obj, F, model=model, min_feasible=level)
            except NoFeasibleDesign:
                regrets.append(regret(best, 0.0))
                statuses.append("refused")
                continue
            r = simulate_grasp(FinRayDesign(c.a, c.h), obj, F, material=material, geometry=geometry, **grasp)
            regrets.append(regret(best, r.quality))
            statuses.append(r.status)
        out[str(level)][split] = {"regrets": regrets, "statuses": statuses}
print(json.dumps(out))
"""


def summary(regrets, statuses: list[str]) -> dict:
    """regret_summary's figures and the number of choices."""
    return regret_summary(regrets, statuses) | {"choices": int(np.size(regrets))}


def scored(tree: Path, model: Path, seed: int, queries: Path, levels: list[float]) -> dict[str, dict]:
    """One seed's row at each threshold: the model's test metrics and its regrets on each split,
    by `tree`'s code."""
    done = subprocess.run(
        [sys.executable, "-c", SCORE, str(model.resolve()), str(queries), json.dumps(levels)],
        cwd=tree, env=tree_env(tree), capture_output=True, text=True,
    )  # fmt: skip
    if done.returncode:
        raise SystemExit(f"scoring {model} by the code in {tree} failed:\n{done.stderr[-3000:]}")
    by_level = json.loads(done.stdout.strip().splitlines()[-1])
    metrics = json.loads((model / "metadata.json").read_text())["metrics"]
    row = fit_row(seed, model, metrics)
    return {
        level: row | {split: summary(c["regrets"], c["statuses"]) | {"per_query": c} for split, c in splits.items()}
        for level, splits in by_level.items()
    }


def base_model(tree: Path, commit: str, seed: int) -> Path:
    """The base's model of `seed`, kept in KEPT/HASH/seed: trained by the base's own train.py in
    `tree` on its copy of DATASET, unless the one kept there was trained on the same dataset."""
    kept = KEPT / commit[:12] / str(seed)
    stamp = {"commit": commit, "seed": seed, "manifest_hash": manifest_hash(DATASET)}
    if (kept / "base.json").exists() and json.loads((kept / "base.json").read_text()) == stamp:
        return kept
    folder = f"seeds/{seed}"
    overrides = [f"train.seed={seed}", "train.progress=false", "mlflow.alias=null", "mlflow.registered_model=null"]
    overrides += [f"paths.{k}={k}/{folder}" for k in ("models", "reports", "checkpoints")]
    done = subprocess.run(
        [sys.executable, "train.py", f"+experiment={EXPERIMENT}", *overrides],
        cwd=tree, env=tree_env(tree), capture_output=True, text=True,
    )  # fmt: skip
    if done.returncode:
        raise SystemExit(f"the base's train.py (seed {seed}) failed:\n{done.stderr[-3000:]}")
    shutil.rmtree(kept, ignore_errors=True)
    shutil.copytree(tree / "models" / folder, kept)
    (kept / "base.json").write_text(json.dumps(stamp))
    return kept


def code_rows(commit: str | None, seeds: list[int], queries: dict, levels: list[float]) -> dict[str, list[dict]]:
    """Each threshold's rows, one a seed, trained and scored by the base's code (commit) or this code (None)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "queries.json"
        path.write_text(json.dumps(queries))
        if commit is None:
            rows = [scored(ROOT, seed_model(EXPERIMENT, seed), seed, path, levels) for seed in seeds]
        else:
            with checked_out(commit) as tree:
                shutil.copytree(DATASET, tree / DATASET)  # the base trains on it, and its models' metadata name it
                rows = [scored(tree, base_model(tree, commit, seed), seed, path, levels) for seed in seeds]
    return {str(level): [r[str(level)] for r in rows] for level in levels}


def pooled_choices(rows: list[dict]) -> tuple[np.ndarray, list[str]]:
    """(seeds, queries) regrets of every seed's choices on both splits, and their FE statuses."""
    regrets = np.array([[r for k in SPLITS for r in row[k]["per_query"]["regrets"]] for row in rows])
    return regrets, [s for row in rows for k in SPLITS for s in row[k]["per_query"]["statuses"]]


def difference(head: list[dict], base: list[dict], draws: int = 4000) -> dict:
    """This code's pooled median and 95th-percentile regret less the base's, and the 5th and 95th
    percentiles of the same under the queries resampled (each drawn query keeps both codes' seeds)."""
    h, b = pooled_choices(head)[0], pooled_choices(base)[0]
    rng, n = np.random.default_rng(0), h.shape[1]
    stats = {"median": np.median, "p95": lambda x: np.percentile(x, 95)}
    out = {}
    for name, f in stats.items():
        drawn = [f(h[:, q]) - f(b[:, q]) for q in (rng.integers(0, n, n) for _ in range(draws))]
        out[name] = {"value": float(f(h) - f(b)), "interval_90": [float(np.percentile(drawn, p)) for p in (5, 95)]}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default=BASE, help=f"the commit whose recipe to measure against (default {BASE})")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--min-feasible", type=float, nargs="+", default=[0.9, 0.95], help="thresholds to score at")
    parser.add_argument("--json", default="reports/benchmarks/recipe_regret.json")
    args = parser.parse_args()
    if any(s < 0 for s in args.seeds) or len(set(args.seeds)) < len(args.seeds):
        parser.error(f"--seeds: {args.seeds} must be distinct and at least 0")
    if not all(0 <= v < 1 for v in args.min_feasible):
        parser.error(f"--min-feasible: {args.min_feasible} must each lie in [0, 1)")
    queries = held_out_queries(EXPERIMENT, parser)
    if not (DATASET / "manifest.json").exists():
        parser.error(f"{DATASET} has no dataset: run python -m surrogate.generate +experiment={EXPERIMENT}")
    commit, subject = commit_of(args.base)
    codes = {
        name: code_rows(c, args.seeds, queries, args.min_feasible) for name, c in (("head", None), ("base", commit))
    }
    pooled = {name: {lv: summary(*pooled_choices(rows)) for lv, rows in by.items()} for name, by in codes.items()}
    differences = {lv: difference(codes["head"][lv], codes["base"][lv]) for lv in codes["head"]}
    _print(codes, pooled, differences, subject)
    figures = {"experiment": EXPERIMENT, "base": subject, "queries": {k: len(q) for k, q in queries.items()}}
    write_figures(args.json, figures | {"codes": codes, "pooled": pooled, "difference": differences})


def _print(codes: dict, pooled: dict, differences: dict, subject: str) -> None:
    """Each threshold's seeds and pooled figures for both codes, and the difference."""
    print(f"base: {subject}")
    for level, diff in differences.items():
        print(f"min_feasible {level}:")
        for name, by in codes.items():
            seeds = "; ".join(
                f"seed {row['seed']} "
                + ", ".join(
                    f"{k} {100 * row[k]['median_regret']:.2f}% / {100 * row[k]['p95_regret']:.2f}%" for k in SPLITS
                )
                for row in by[level]
            )
            p = pooled[name][level]
            print(
                f"  {'this code' if name == 'head' else 'base'}: {seeds}; pooled over {p['choices']} choices: median "
                f"{100 * p['median_regret']:.2f}%, 95th pct {100 * p['p95_regret']:.2f}%, mean "
                f"{100 * p['mean_regret']:.2f}%, collapses {p['collapses']}, refused {p['no_answer']}"
            )
        print(
            "  this code less the base: "
            + ", ".join(
                f"{k} {100 * d['value']:+.2f} pt (90% [{100 * lo:+.2f}, {100 * hi:+.2f}])"
                for k, d in diff.items()
                for lo, hi in [d["interval_90"]]
            )
        )


if __name__ == "__main__":
    main()

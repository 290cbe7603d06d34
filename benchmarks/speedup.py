"""This code's FE and dataset factory against an earlier commit's, in one run on the same cores.

    python benchmarks/speedup.py [--base 2276616] [--cases 128] [--passes 3] [--gen-cases 192] [--rounds 2]

These cores' speed moves by 2.5-4x within an hour, so a time in milliseconds says as much about
the hour as about the code; a ratio measured in one run does not. The base commit is checked out
into a temporary git worktree (the default, 2276616, is the factory before one press for every
force: one FE case for each dataset row), and both trees run on this interpreter, in turn:

- simulate_grasp at one force, on the same Sobol cases over this code's dataset box: one warm
  worker process for each tree, taking the cases in turn (which tree goes first alternates), for
  `--passes` passes; each case's median over the passes, then the median and mean over the cases.
- each tree's own dataset factory on 2 workers and its own tpu95a plan, `--gen-cases` cases a run
  (the base: one row a case; this code: forces_per_case rows a case), alternating for `--rounds`
  rounds after one untimed run each (the worktree's numba cache is compiled then); rows/s and
  cases/s, medians over the rounds.
- solve_frame on fe.py's 50-element cantilever in both trees, in turn. Its code changed too, so it
  gauges the machine only against the same tree's figure from another run.

Prints the ratios and writes reports/benchmarks/speedup.json. Needs git and the project's history
(a clone has it).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from _cases import sobol_cases, write_figures
from _worktree import ROOT, checked_out, commit_of, tree_env

BASE = "2276616"  # the factory before one press for every force (one FE case a dataset row)

FE_WORKER = """
import json, sys, time
import surrogate
from surrogate import FinRayDesign, Superquadric, simulate_grasp
cases = json.loads(sys.stdin.readline())
simulate_grasp(FinRayDesign(0.8, 10), Superquadric(30, 30, 1.0), 2.0)  # numba's code loaded
print(surrogate.__file__, flush=True)
for line in sys.stdin:
    c = cases[int(line)]
    start = time.perf_counter()
    r = simulate_grasp(FinRayDesign(c["a"], c["h"]), Superquadric(c["a1"], c["a2"], c["e2"]), c["F"])
    print(time.perf_counter() - start, r.status, flush=True)
"""

GEN_WORKER = """
import json, sys, time
from pathlib import Path
import pyarrow.parquet as pq
from surrogate.generate import generate
tree, out, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
try:
    from surrogate.jobs import compose_config
    cfg = compose_config("+experiment=tpu95a", f"paths.dataset={out}", f"generate.n_cases={n}",
                         "generate.n_jobs=2", "generate.chunk_size=4")
except ImportError:  # before the one-press factory: the configs in conf/, one row a case
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf
    with initialize_config_dir(config_dir=f"{tree}/conf", version_base="1.3"):
        cfg = OmegaConf.to_container(compose("config", overrides=[
            "+experiment=tpu95a", f"generate.out={out}", f"generate.n_samples={n}", "generate.n_jobs=2",
            "generate.chunk_size=16"]), resolve=True)
start = time.perf_counter()
generate(cfg, progress=False)
seconds = time.perf_counter() - start
rows = sum(pq.read_metadata(f).num_rows for f in Path(out).glob("*.parquet"))
print(json.dumps({"seconds": seconds, "rows": rows, "cases": n}))
"""

CANTILEVER = """
import time, numpy as np
from surrogate import Frame, Material, solve_frame
L, t, b, ne = 100.0, 1.0, 10.0, 50
mat = Material("steel-like", E=1000.0, nu=0.3, yield_strength=1e9, breaking_strength=1e9)
nodes = np.column_stack([np.linspace(0, L, ne + 1), np.zeros(ne + 1)])
elements = np.column_stack([np.arange(ne), np.arange(1, ne + 1)])
frame = Frame(nodes, elements, np.full(ne, t), b, front=np.arange(ne + 1), base=np.array([0]))
loads = np.zeros((ne + 1, 3))
loads[-1, 1] = 2.0 * mat.E * b * t**3 / 12 / L**2  # P L^2 / EI = 2, as fe.py
times = []
for _ in range(31):
    start = time.perf_counter()
    solve_frame(frame, mat, loads, steps=4)
    times.append(time.perf_counter() - start)
print(float(np.median(times[1:])))
"""


def _output(tree: Path, code: str, *args: str) -> str:
    """The last line `code` prints, run by `tree`'s code; SystemExit with its error output when it fails."""
    done = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=tree_env(tree))
    if done.returncode:
        raise SystemExit(f"a run of the code in {tree} failed:\n{done.stderr[-3000:]}")
    return done.stdout.strip().splitlines()[-1]


def fe_cases(trees: dict[str, Path], n: int, passes: int) -> dict:
    """Each tree's per-case simulate_grasp times, the two warm workers taking the cases in turn."""
    cases = [{k: float(v) for k, v in c.items()} for c in sobol_cases(n, 0)]
    workers = {}
    for name, tree in trees.items():
        p = subprocess.Popen(
            [sys.executable, "-c", FE_WORKER],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=tree_env(tree),
        )
        p.stdin.write(json.dumps(cases) + "\n")
        p.stdin.flush()
        loaded = Path(p.stdout.readline().strip())
        if tree.resolve() not in loaded.resolve().parents:
            raise SystemExit(f"the {name} worker imported {loaded}, not the tree at {tree}")
        workers[name] = p
    seconds = {name: np.zeros((passes, n)) for name in trees}
    statuses: dict[str, list[str]] = {name: [""] * n for name in trees}
    names = list(trees)
    for k in range(passes):
        for i in range(n):
            for name in names if (i + k) % 2 == 0 else names[::-1]:
                workers[name].stdin.write(f"{i}\n")
                workers[name].stdin.flush()
                wall, status = workers[name].stdout.readline().split()
                seconds[name][k, i], statuses[name][i] = float(wall), status
    for p in workers.values():
        p.stdin.close()
        p.wait()
    out = {}
    for name in trees:
        ms = 1e3 * np.median(seconds[name], axis=0)
        out[name] = {
            "median_ms": float(np.median(ms)),
            "mean_ms": float(ms.mean()),
            "failed": statuses[name].count("failed") / n,
        }
    return out


def factory(trees: dict[str, Path], n: int, rounds: int, tmp: Path) -> dict:
    """Each tree's dataset rate on 2 workers: rows/s and cases/s, medians over the rounds."""

    def run(name: str, tag: str) -> dict:
        return json.loads(_output(trees[name], GEN_WORKER, str(trees[name]), str(tmp / f"{name}-{tag}"), str(n)))

    for name in trees:
        run(name, "warm-up")
    runs: dict[str, list[dict]] = {name: [] for name in trees}
    for k in range(rounds):
        for name in list(trees) if k % 2 == 0 else list(trees)[::-1]:
            runs[name].append(run(name, str(k)))
    return {
        name: {
            "rows_per_s": float(np.median([r["rows"] / r["seconds"] for r in rs])),
            "cases_per_s": float(np.median([r["cases"] / r["seconds"] for r in rs])),
            "rows_per_case": rs[0]["rows"] / rs[0]["cases"],
        }
        for name, rs in runs.items()
    }


def cantilever(trees: dict[str, Path], rounds: int = 3) -> dict:
    """solve_frame's median on the cantilever, ms, for each tree (the trees in turn, `rounds` times)."""
    times: dict[str, list[float]] = {name: [] for name in trees}
    for _ in range(rounds):
        for name, tree in trees.items():
            times[name].append(1e3 * float(_output(tree, CANTILEVER)))
    return {name: float(np.median(t)) for name, t in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default=BASE, help=f"the commit to measure against (default {BASE})")
    parser.add_argument("--cases", type=int, default=128, help="Sobol cases of simulate_grasp (default 128)")
    parser.add_argument("--passes", type=int, default=3, help="passes over the cases (default 3)")
    parser.add_argument("--gen-cases", type=int, default=192, help="cases a dataset run (default 192)")
    parser.add_argument("--rounds", type=int, default=2, help="timed dataset runs of each tree (default 2)")
    parser.add_argument("--json", default="reports/benchmarks/speedup.json", help="where to write the figures")
    args = parser.parse_args()
    for name in ("cases", "passes", "gen_cases", "rounds"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} = {getattr(args, name)}: must be at least 1")
    _, subject = commit_of(args.base)
    with checked_out(args.base) as base, tempfile.TemporaryDirectory() as tmp:
        trees = {"base": base, "head": ROOT}
        fe = fe_cases(trees, args.cases, args.passes)
        gen = factory(trees, args.gen_cases, args.rounds, Path(tmp))
        yardstick = cantilever(trees)
    _print(args, subject, fe, gen, yardstick)
    figures = {"base": subject, "cases": args.cases, "passes": args.passes, "gen_cases": args.gen_cases}
    figures |= {"rounds": args.rounds, "fe": fe, "generate": gen, "cantilever_ms": yardstick}
    write_figures(args.json, figures)


def _print(args, subject: str, fe: dict, gen: dict, yardstick: dict) -> None:
    print(f"machine: {os.cpu_count()} cores; base {subject}")
    for name in ("base", "head"):
        f, g = fe[name], gen[name]
        print(
            f"  {name}: simulate_grasp median {f['median_ms']:.1f} ms, mean {f['mean_ms']:.1f} ms, failed "
            f"{f['failed']:.1%} ({args.cases} cases x {args.passes} passes); dataset {g['rows_per_s']:.1f} rows/s, "
            f"{g['cases_per_s']:.1f} cases/s on 2 workers; cantilever {yardstick[name]:.2f} ms"
        )
    print(
        f"  head / base: simulate_grasp median x{fe['head']['median_ms'] / fe['base']['median_ms']:.2f}, mean "
        f"x{fe['head']['mean_ms'] / fe['base']['mean_ms']:.2f}; dataset rows/s "
        f"x{gen['head']['rows_per_s'] / gen['base']['rows_per_s']:.1f}; cantilever "
        f"x{yardstick['head'] / yardstick['base']:.2f}"
    )


if __name__ == "__main__":
    main()

"""Throughput of the dataset factory: rows and FE traces per second on 1 and on N workers.

    python benchmarks/generate.py [--experiment tpu95a] [--cases 64] [--jobs 2]

Runs the experiment's plan (its box, its forces per case and its capacity probe) with `--cases`
cases into temporary folders, once with one worker and once with `--jobs` workers (local process
pool), and prints rows/s and traces/s for each, the parallel efficiency (speed-up / workers), and
the share of cases whose capacity the trace measured, among those whose capacity lies under the
probe ceiling (the top of the force range x probe): a case whose trace reached the ceiling has
its capacity above it, every other one should have hit a limit point or the stroke limit. Worker
start-up and numba's cached-code loading count. Writes reports/benchmarks/generate.json.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

from _cases import stamped

from surrogate.data import load_dataset
from surrogate.generate import Settings, generate, probe_ceiling
from surrogate.jobs import compose_config


def config(experiment: str, cases: int, jobs: int, out: Path) -> dict:
    return compose_config(
        f"+experiment={experiment}",
        f"paths.dataset={out}",
        f"generate.n_cases={cases}",
        f"generate.n_jobs={jobs}",
        "generate.chunk_size=4",
    )


def run(cfg: dict) -> float:
    start = time.perf_counter()
    generate(cfg, progress=False)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", default="tpu95a")
    parser.add_argument("--cases", type=int, default=64, help="cases (FE traces) per run (default 64)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 2, help="workers of the parallel run")
    parser.add_argument("--json", default="reports/benchmarks/generate.json", help="where to write the figures")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        one_cfg = config(args.experiment, args.cases, 1, Path(tmp) / "one")
        many_cfg = config(args.experiment, args.cases, args.jobs, Path(tmp) / "many")
        one, many = run(one_cfg), run(many_cfg)
        df = load_dataset(Path(tmp) / "many")
    s = Settings.from_config(many_cfg["generate"])
    ceiling = probe_ceiling(s)
    rows = len(df)
    per_case = df.groupby("case_id").first()
    exact = per_case["capacity_exact"].to_numpy(bool)
    reached_ceiling = ~exact & (per_case["capacity"].to_numpy(float) >= (ceiling or float("inf")) * (1 - 1e-9))
    inside = ~reached_ceiling
    share = float(exact.sum() / max(inside.sum(), 1))
    failed = float((df["status"] == "failed").mean())
    out = {
        "experiment": args.experiment,
        "cases": args.cases,
        "forces_per_case": s.forces_per_case,
        "rows": rows,
        "probe_ceiling_n": ceiling,
        "jobs": args.jobs,
        "rows_per_s_1": rows / one,
        "rows_per_s_n": rows / many,
        "traces_per_s_1": args.cases / one,
        "traces_per_s_n": args.cases / many,
        "parallel_efficiency": one / many / args.jobs,
        "exact_capacity_share_inside": share,
        "exact_capacity_share_all": float(exact.mean()),
        "failed_rows": failed,
    }
    print(
        f"machine: {os.cpu_count()} cores; experiment {args.experiment}: {args.cases} cases x "
        f"{s.forces_per_case} forces = {rows} rows per run; capacity probed up to {ceiling} N; python "
        f"{sys.version.split()[0]}"
    )
    print(f"  1 worker : {out['rows_per_s_1']:6.1f} rows/s, {out['traces_per_s_1']:5.2f} FE traces/s")
    print(f"  {args.jobs} workers: {out['rows_per_s_n']:6.1f} rows/s, {out['traces_per_s_n']:5.2f} FE traces/s")
    print(
        f"  parallel efficiency: {out['parallel_efficiency']:.0%} (speed-up {one / many:.2f}x on {args.jobs} workers)"
    )
    print(
        f"  exact capacity: {share:.1%} of the {int(inside.sum())} cases whose capacity lies under {ceiling} N "
        f"({exact.mean():.1%} of all cases); failed rows {failed:.2%}"
    )
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(stamped(out), indent=2))
    print(f"figures written to {args.json}")


if __name__ == "__main__":
    main()

"""Throughput of the dataset factory: cases per second on 1 and on all cores, and the efficiency.

    python benchmarks/generate.py [--n 256] [--jobs 2]

Runs the `small` experiment's Sobol plan with n cases into temporary folders, once with one
worker and once with `--jobs` workers (local process pool), and prints cases/s for each and the
parallel efficiency (speed-up / workers), then the parallel run again without the capacity probe
(generate.probe=1) for what probing costs. Worker start-up and numba's cached-code loading count.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from surrogate.generate import generate

CONF = Path(__file__).resolve().parents[1] / "conf"


def run(n: int, jobs: int, out: Path, *extra: str) -> float:
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(
            "config",
            overrides=[
                "+experiment=small",
                f"generate.out={out}",
                f"generate.n_samples={n}",
                f"generate.n_jobs={jobs}",
                "generate.chunk_size=16",
                *extra,
            ],
        )
    start = time.perf_counter()
    generate(OmegaConf.to_container(cfg, resolve=True), progress=False)
    return n / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=256, help="cases per run (default 256)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 2, help="workers of the parallel run")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        one = run(args.n, 1, Path(tmp) / "one")
        many = run(args.n, args.jobs, Path(tmp) / "many")
        plain = run(args.n, args.jobs, Path(tmp) / "plain", "generate.probe=1")
    print(
        f"machine: {os.cpu_count()} cores; {args.n} Sobol cases of the small experiment per run; python "
        f"{sys.version.split()[0]}"
    )
    print(f"  1 worker : {one:6.1f} cases/s")
    print(f"  {args.jobs} workers: {many:6.1f} cases/s")
    print(f"  parallel efficiency: {many / one / args.jobs:.0%} (speed-up {many / one:.2f}x on {args.jobs} workers)")
    print(
        f"  {args.jobs} workers without the capacity probe (generate.probe=1): {plain:6.1f} cases/s; the probe costs "
        f"{plain / many - 1:.0%}"
    )


if __name__ == "__main__":
    main()

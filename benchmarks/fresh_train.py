"""What a new user's first `make train` costs: a clean clone, the environment, the dataset, the fit.

    python benchmarks/fresh_train.py [--repo .] [--keep] [--against 2276616]

Clones the repository's committed HEAD into a temporary folder (nothing of this checkout's data,
models, environment or MLflow database comes along), runs `make env` and then `make train` there,
and times each; the training job's own timing (reports/tpu95a/metrics.json in the clone: the
dataset, the fit, the calibration, the test) splits the second. pip may use this machine's download
cache, as a user's second install would. With --against REF, a clone checked out at REF runs its
own `make env` and `make train` first, just before HEAD's (in sequence: these cores' speed moves
within the hour, so the two are read together; 2276616 is the factory before one press for every
force). Writes reports/benchmarks/fresh_train.json here.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _cases import stamped
from _worktree import commit_of


def timed(command: list[str], cwd: Path, log: Path) -> float:
    """Wall seconds of `command` run in `cwd`, its output appended to `log`; a failure ends the benchmark."""
    start = time.perf_counter()
    with log.open("a") as out:
        done = subprocess.run(command, cwd=cwd, stdout=out, stderr=subprocess.STDOUT)
    if done.returncode != 0:
        sys.exit(f"{' '.join(command)} failed with exit code {done.returncode}; its output is in {log}")
    return time.perf_counter() - start


def fresh_run(repo: Path, commit: str | None, keep: bool) -> dict:
    """A clean clone's `make env` and `make train` at `commit` (None: HEAD): the figures, each step's seconds."""
    work = Path(tempfile.mkdtemp(prefix="fresh_train_"))
    clone, log = work / "clone", work / "log.txt"
    subprocess.run(["git", "clone", "--quiet", str(repo), str(clone)], check=True)
    if commit is not None:
        subprocess.run(["git", "checkout", "--quiet", "--detach", commit], cwd=clone, check=True)
    env_s = timed(["make", "env"], clone, log)
    train_s = timed(["make", "train"], clone, log)
    metrics = json.loads((clone / "reports" / "tpu95a" / "metrics.json").read_text())
    timing = {k: v for k, v in metrics.items() if k.startswith("time/")}  # time/fit_s -> "fit"
    parts = {k.split("/", 1)[1].removesuffix("_s").replace("_", " "): v for k, v in timing.items()}
    steps = {"environment (make env)": env_s, **{f"train: {k}": v for k, v in parts.items()}}
    steps["train: start-up, tracking and the rest"] = train_s - sum(parts.values())
    full, subject = commit_of("HEAD", clone)
    figures = {"commit": full, "subject": subject, "machine_cores": os.cpu_count(), "total_s": env_s + train_s}
    figures["steps_s"] = steps
    print(f"{subject[:100]}:")
    for step, s in steps.items():
        print(f"  {step:45s} {s:7.1f} s")
    print(f"  {'make train on a fresh clone':45s} {figures['total_s'] / 60:7.1f} min")
    if keep:
        print(f"  the clone: {clone}")
    else:
        shutil.rmtree(work)
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repo", default=".", help="the repository to clone (its committed HEAD)")
    parser.add_argument("--keep", action="store_true", help="keep the clone (its path is printed)")
    parser.add_argument("--against", default=None, help="a commit whose own make train runs first, for comparison")
    parser.add_argument("--json", default="reports/benchmarks/fresh_train.json", help="where to write the figures")
    args = parser.parse_args()
    repo = Path(args.repo).resolve()
    if args.against is not None:
        commit_of(args.against, repo, "--against")  # before any clone: a wrong commit ends it at once
    against = None if args.against is None else fresh_run(repo, args.against, args.keep)
    figures = fresh_run(repo, None, args.keep)
    if against is not None:
        figures["against"] = against
        print(f"HEAD / {args.against}: x{figures['total_s'] / against['total_s']:.2f} of the wall time")
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(stamped(figures), indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()

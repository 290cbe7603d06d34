"""Latency of predict_design with the model loaded, idle and with the cores busy, against FE
brute force on the same grid.

    python benchmarks/design_selection.py [--model models/tpu95a] [--queries 20] [--fe-grid 41] [--json OUT]

Prints the median, min and max wall time of one predict_design call on random in-range objects
and forces (queries with no feasible design count too: they are answered by NoFeasibleDesign),
first on an idle machine, then with one process per core spinning (as when FE sweeps run beside
it), each with the search on one torch thread (the default) and on torch's own thread count; then
the FE brute-force time of one query on fe_grid x fe_grid designs on all cores, and the speed-up.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import time
from pathlib import Path

import numpy as np
import torch
from _cases import stamped

from surrogate.baselines import select_fe
from surrogate.select import NoFeasibleDesign, load_selector_model, predict_design


def _spin() -> None:  # a busy core
    while True:
        pass


def _median_ms(queries, model: str, threads: int | None) -> np.ndarray:
    times = []
    for obj, F in queries:
        t0 = time.perf_counter()
        try:
            predict_design(obj, F, model=model, threads=threads)
        except NoFeasibleDesign:
            pass
        times.append(time.perf_counter() - t0)
    return np.array(times) * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="models/tpu95a")
    parser.add_argument("--queries", type=int, default=20)
    parser.add_argument("--fe-grid", type=int, default=41)
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    parser.add_argument("--json", default="reports/benchmarks/design_selection.json")
    args = parser.parse_args()
    net, meta = load_selector_model(args.model)
    rng = np.random.default_rng(0)
    queries = [
        (
            {"a1": float(rng.uniform(18, 48)), "a2": float(rng.uniform(18, 48)), "e2": float(rng.uniform(0.2, 1.4))},
            float(rng.uniform(1, 4.5)),
        )
        for _ in range(args.queries)
    ]
    for threads in (1, None):  # warm-up: first-call allocations and the screening dtype's timing
        _median_ms(queries[:2], args.model, threads)
    out: dict = {"machine_cores": os.cpu_count(), "model": meta["source"], "queries": args.queries}
    for load in ("idle", "busy"):
        spinners = []
        if load == "busy":
            spinners = [mp.Process(target=_spin, daemon=True) for _ in range(os.cpu_count() or 2)]
            for p in spinners:
                p.start()
            time.sleep(0.5)
        try:
            for threads, label in ((1, "one_thread"), (None, "torch_default_threads")):
                ms = _median_ms(queries, args.model, threads)
                out[f"{load}/{label}"] = {"median_ms": float(np.median(ms)), "min_ms": ms.min(), "max_ms": ms.max()}
        finally:
            for p in spinners:
                p.terminate()
                p.join()
    one, default = out["idle/one_thread"]["median_ms"], out["busy/one_thread"]["median_ms"]
    out["busy_over_idle_one_thread"] = default / one
    out["torch_threads"] = torch.get_num_threads()
    fe = select_fe("chips_can", 3.0, meta=meta, grid=args.fe_grid, n_jobs=args.jobs)
    out["fe_brute_force_s"] = fe["wall_time"]
    out["speedup"] = fe["wall_time"] / (one / 1e3)
    print(f"machine: {os.cpu_count()} cores; model {meta['source']}")
    for load in ("idle", "busy"):
        for label in ("one_thread", "torch_default_threads"):
            r = out[f"{load}/{label}"]
            print(
                f"predict_design, {load}, {label.replace('_', ' ')} ({args.queries} queries): median "
                f"{r['median_ms']:.1f} ms, min {r['min_ms']:.1f} ms, max {r['max_ms']:.1f} ms"
            )
    print(f"busy / idle, one thread: {out['busy_over_idle_one_thread']:.2f}x")
    print(
        f"FE brute force, {args.fe_grid} x {args.fe_grid} designs, chips can at 3 N, {args.jobs} workers: "
        f"{fe['wall_time']:.1f} s"
    )
    print(f"speed-up (idle, one thread): {out['speedup']:.0f}x")
    path = Path(args.json)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(stamped(out, [args.model]), indent=2, default=float))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()

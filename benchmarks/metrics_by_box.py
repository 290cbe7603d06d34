"""The trained surrogate's test metrics inside and outside the old design box (h <= 16 mm).

    python benchmarks/metrics_by_box.py [--experiment tpu95a] [--h 16] [--json reports/benchmarks/metrics_by_box.json]

The design box grew from h in [4, 16] mm to [4, 30] mm; metrics quoted before that were over the
narrow box. This splits the test rows of the experiment's split (`make train`'s model and dataset)
at h = `--h` and prints the same metrics as training does (surrogate.training.metrics) on each part,
and writes them to `--json`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch
import yaml
from _cases import write_figures

from surrogate.data import load_dataset
from surrogate.model_files import load_model
from surrogate.training import metrics, predict_surrogate, split, to_tensors

KEYS = ("flank_rmse_rel", "quality_mae", "feasible_acc", "feasible_brier", "capacity_rmse_rel", "n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", default="tpu95a")
    parser.add_argument("--h", type=float, default=16.0, help="where to split the rib spacing, mm")
    parser.add_argument("--json", default="reports/benchmarks/metrics_by_box.json")
    args = parser.parse_args()
    config = Path("reports") / args.experiment / "config.yaml"
    if not config.exists():
        parser.error(f"{config} is missing: train the experiment first (make train)")
    torch.set_num_threads(1)
    cfg = yaml.safe_load(config.read_text())
    length = float(cfg["geometry"]["L"])
    df = load_dataset(cfg["paths"]["dataset"])
    net, _ = load_model(cfg["paths"]["models"])
    parts = split(df, cfg["data"], {"object": cfg["generate"]["object"], "design": cfg["generate"]["design"]})
    tensors = to_tensors(df, length)
    test = parts["test"]
    by_side = {}
    for name, inside in ((f"h <= {args.h:g} mm", True), (f"h > {args.h:g} mm", False)):
        rows = test[(df.h.to_numpy()[test] <= args.h) == inside]
        sub = tensors.subset(rows)
        m = metrics(predict_surrogate(net, sub.x), sub, length)
        by_side[name] = {k: float(m[k]) for k in KEYS if k in m}
        print(f"test rows with {name}: " + ", ".join(f"{k} {m[k]:.4g}" for k in KEYS if k in m))
    write_figures(args.json, {"experiment": args.experiment, "h": args.h, "parts": by_side}, [cfg["paths"]["models"]])


if __name__ == "__main__":
    main()

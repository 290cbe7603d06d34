"""Calibration of P(feasible) on held-out objects: the capacity head against the over-shot logit.

    python benchmarks/feasibility.py [--model models/tpu95a] [--experiment tpu95a]

On the test split of the experiment's dataset (whole object cells training never saw, and the
held-out designs), prints for both estimates of P(feasible) of one model, P(F < capacity) from
the capacity head and 1 - sigmoid(over-shot logit) from the quality head: the accuracy of
P > 0.5, the Brier score (mean squared error of the probability), and the share of over-shot rows
called feasible with P > 0.9; over all test rows and over the rows within 20% of their predicted
capacity, where the best designs are. Then the reliability of the capacity head's P(feasible):
for bins of the predicted probability, how often the rows in the bin were feasible; and the
rms of the capacity errors over their predicted spread (1 = calibrated) on the rows of the
object cells training never saw where the FE measured the capacity.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch
import yaml

from surrogate.data import load_dataset
from surrogate.model_files import load_model
from surrogate.training import split, to_tensors, unseen_object_rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="models/tpu95a")
    parser.add_argument("--experiment", default="tpu95a")
    args = parser.parse_args()
    cfg = yaml.safe_load((Path("reports") / args.experiment / "config.yaml").read_text())
    net, meta = load_model(args.model)
    df = load_dataset(meta["data"]["path"])
    tensors = to_tensors(df, float(cfg["geometry"]["L"]))
    parts = split(df, cfg["data"], {"object": cfg["generate"]["object"], "design": cfg["generate"]["design"]})
    test = tensors.subset(parts["test"])
    x, valid = test.x, test.not_failed > 0
    with torch.no_grad():
        p = net(x[valid])
    feasible = test.feasible[valid].numpy()
    near = np.abs(np.log(p.capacity.numpy() / x[valid, 2].numpy())) < np.log(1.2)
    print(
        f"model {args.model}; test rows {int(valid.sum())} (not failed), of which {int(near.sum())} within 20% of "
        "their capacity"
    )
    for name, prob in (("capacity head", p.feasible.numpy()), ("over-shot logit", 1.0 - p.overshot.numpy())):
        for label, rows in (("all", np.ones_like(near)), ("near", near)):
            pr, y = prob[rows], feasible[rows]
            print(
                json.dumps(
                    {
                        "estimate": name,
                        "rows": label,
                        "accuracy": round(float(np.mean((pr > 0.5) == y)), 4),
                        "brier": round(float(np.mean((pr - y) ** 2)), 4),
                        "overshot_called_feasible": round(float(np.mean((pr > 0.9) & ~y)), 4),
                    }
                )
            )
    prob = p.feasible.numpy()
    for lo, hi in ((0.0, 0.1), (0.1, 0.5), (0.5, 0.9), (0.9, 0.99), (0.99, 1.01)):
        rows = (prob >= lo) & (prob < hi)
        if rows.any():
            print(
                json.dumps(
                    {
                        "predicted P(feasible)": [lo, min(hi, 1.0)],
                        "rows": int(rows.sum()),
                        "mean predicted": round(float(prob[rows].mean()), 4),
                        "observed feasible": round(float(feasible[rows].mean()), 4),
                    }
                )
            )
    held = unseen_object_rows(parts)
    unseen = tensors.subset(held)
    exact = (unseen.capacity_exact > 0) & (unseen.not_failed > 0)
    with torch.no_grad():
        h = net(unseen.x[exact])
    z = (torch.log(h.capacity) - unseen.log_capacity[exact]) / h.capacity_std
    print(
        json.dumps(
            {
                "held-out objects, exact capacities": int(exact.sum()),
                "capacity_scale": round(float(net.capacity_scale), 3),
                "rms error / predicted spread": round(float(z.pow(2).mean().sqrt()), 3),
                "share over-predicted by > 2 spreads": round(float((z > 2).float().mean()), 4),
            }
        )
    )


if __name__ == "__main__":
    main()

"""Where predict_design's choices fall in the design box: every library object at 1, 2 and 3 N.

    python benchmarks/design_choices.py [--model models/tpu95a] [--forces 1 2 3]

Prints, per object and force, the surrogate's choice (a, h), its predicted w_G and P(feasible),
whether the object lies inside the training ranges, and which bounds of the model's design box the
choice sits on (or, where predict_design finds no design it can vouch for, why); then how many sit
on each bound. benchmarks/design_box.py does the same with the FE
brute force (the truth, far slower).
"""

from __future__ import annotations

import argparse
import json
import os
import warnings
from pathlib import Path

import numpy as np
from _cases import stamped

from surrogate.objects import load_library
from surrogate.select import NoFeasibleDesign, load_selector_model, predict_design


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="models/tpu95a")
    parser.add_argument("--forces", type=float, nargs="+", default=(1.0, 2.0, 3.0))
    parser.add_argument("--json", default="reports/benchmarks/design_choices.json", help="where to write the figures")
    args = parser.parse_args()
    _, meta = load_selector_model(args.model)
    box = meta["input_ranges"]["design"]
    print(f"machine: {os.cpu_count()} cores; model {args.model}; design box a {box['a']}, h {box['h']} mm")
    print(
        f"{'object':18s} {'F N':>4s} {'a mm':>5s} {'h mm':>5s} {'w_G':>6s} {'P(feas)':>7s} {'in range':>8s}  bounds hit"
    )
    rows, counts = [], {"a low": 0, "a high": 0, "h low": 0, "h high": 0, "no answer": 0, "total": 0}
    for name in load_library():
        for F in args.forces:
            counts["total"] += 1
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # out-of-range objects are flagged in the result
                try:
                    c = predict_design(name, F, model=args.model)
                except NoFeasibleDesign as refusal:
                    counts["no answer"] += 1
                    print(f"{name:18s} {F:4.1f}  no answer: {refusal}")
                    rows.append({"object": name, "F": F, "no_answer": str(refusal)})
                    continue
            hits = [
                f"{key} {side}"
                for key, value in (("a", c.a), ("h", c.h))
                for side, bound in (("low", box[key][0]), ("high", box[key][1]))
                if np.isclose(value, bound, atol=0.026)  # the print grid is 0.05 mm
            ]
            for hit in hits:
                counts[hit] += 1
            print(
                f"{name:18s} {F:4.1f} {c.a:5.2f} {c.h:5.2f} {c.quality:6.3f} {c.feasible_prob:7.3f} "
                f"{str(c.in_distribution):>8s}  {', '.join(hits)}"
            )
            rows.append(
                {
                    "object": name,
                    "F": F,
                    "a": c.a,
                    "h": c.h,
                    "quality": c.quality,
                    "feasible_prob": c.feasible_prob,
                    "in_distribution": c.in_distribution,
                    "bounds": hits,
                }
            )
    print("counts:", counts)
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(
        json.dumps(stamped({"model": args.model, "box": box, "rows": rows, "counts": counts}, [args.model]), indent=2)
    )
    print(f"figures written to {args.json}")


if __name__ == "__main__":
    main()

"""Where the FE optimum of each library object falls in the design box, at 1, 2 and 3 N.

    python benchmarks/design_box.py [--grid-a 13] [--grid-h 14] [--a 0.4 1.6] [--h 4 30] [--jobs 2]

FE brute force (the real physics, no surrogate) on a grid over a box wider than the training one,
so that an optimum on the training box's bound shows whether the bound decided it. Prints, per
object and force, the best design, its quality, and which bounds of the training box
(conf/generate/default.yaml: a in [0.4, 1.6], h in [4, 16]) it sits on or beyond.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from surrogate.generate import physics_from_config
from surrogate.objects import load_library
from surrogate.select import fe_quality_map

TRAIN_BOX = {"a": (0.4, 1.6), "h": (4.0, 16.0)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-a", type=int, default=13)
    parser.add_argument("--grid-h", type=int, default=14)
    parser.add_argument("--a", type=float, nargs=2, default=(0.4, 1.6), help="a range, mm")
    parser.add_argument("--h", type=float, nargs=2, default=(4.0, 30.0), help="h range, mm (3 ribs fit up to 31.6)")
    parser.add_argument("--forces", type=float, nargs="+", default=(1.0, 2.0, 3.0))
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    conf = os.path.join(os.path.dirname(__file__), "..", "conf")
    with initialize_config_dir(config_dir=os.path.abspath(conf), version_base="1.3"):
        cfg = OmegaConf.to_container(compose("config"), resolve=True)
    material, geometry, grasp, physics_hash = physics_from_config(cfg)  # type: ignore[arg-type]
    a_values, h_values = np.linspace(*args.a, args.grid_a), np.linspace(*args.h, args.grid_h)
    print(f"machine: {os.cpu_count()} cores; physics {physics_hash}; grid a {args.a} x {args.grid_a}, h {args.h} x {args.grid_h}")
    print(f"{'object':18s} {'F N':>4s} {'a mm':>5s} {'h mm':>5s} {'w_G':>6s} {'best in train box':>18s}  bounds hit")
    counts = {"a low": 0, "a high": 0, "h low": 0, "h high": 0, "beyond h": 0, "none feasible": 0, "total": 0}
    for name, obj in load_library().items():
        for F in args.forces:
            q = fe_quality_map(obj, F, a_values, h_values, material=material, geometry=geometry, grasp=grasp, n_jobs=args.jobs, progress=False)
            counts["total"] += 1
            if not np.any(q > 0):
                counts["none feasible"] += 1
                print(f"{name:18s} {F:4.1f}   no feasible design")
                continue
            i, j = np.unravel_index(int(np.argmax(q)), q.shape)
            a, h = a_values[i], h_values[j]
            inside = np.ix_(a_values <= TRAIN_BOX["a"][1] + 1e-9, h_values <= TRAIN_BOX["h"][1] + 1e-9)
            best_in = float(q[inside].max())
            hits = []
            for key, value, (lo, hi) in (("a", a, TRAIN_BOX["a"]), ("h", h, TRAIN_BOX["h"])):
                if np.isclose(value, lo):
                    hits.append(f"{key} low")
                if np.isclose(value, hi):
                    hits.append(f"{key} high")
            if h > TRAIN_BOX["h"][1] + 1e-9:
                hits.append("beyond h")
            for hit in hits:
                counts[hit] += 1
            print(f"{name:18s} {F:4.1f} {a:5.2f} {h:5.1f} {q[i, j]:6.3f} {best_in:18.3f}  {', '.join(hits)}")
    print("counts:", counts)


if __name__ == "__main__":
    main()

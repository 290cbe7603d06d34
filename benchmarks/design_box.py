"""Where the FE optimum of each library object falls in the design box, at 1, 2 and 3 N.

    python benchmarks/design_box.py [--grid-a 13] [--grid-h 14] [--a LOW HIGH] [--h LOW HIGH] [--jobs 2]

FE brute force (the real physics, no surrogate) on a grid over the design box of
surrogate/conf/generate/default.yaml, or over the box given. Prints, per object and force, the best design,
its quality, the best quality with h <= 16 mm (the box before the physics-fidelity change) and
which bounds of the scanned box the optimum sits on; then how many sit on each bound.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np
from _cases import stamped

from surrogate.baselines import fe_quality_map
from surrogate.generate import physics_from_config
from surrogate.objects import load_library

OLD_H_HIGH = 16.0  # mm, the box's upper bound on h before the physics-fidelity change


def write_json(path: str, data: dict) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(stamped(data), indent=2))
    print(f"figures written to {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-a", type=int, default=13)
    parser.add_argument("--grid-h", type=int, default=14)
    parser.add_argument("--a", type=float, nargs=2, help="a range, mm (default: the config's)")
    parser.add_argument("--h", type=float, nargs=2, help="h range, mm (default: the config's)")
    parser.add_argument("--forces", type=float, nargs="+", default=(1.0, 2.0, 3.0))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--json", default="reports/benchmarks/design_box.json", help="where to write the figures")
    args = parser.parse_args()
    from surrogate.jobs import compose_config

    cfg = compose_config()
    material, geometry, grasp, physics_hash = physics_from_config(cfg)  # type: ignore[arg-type]
    box = {"a": tuple(args.a or cfg["generate"]["design"]["a"]), "h": tuple(args.h or cfg["generate"]["design"]["h"])}
    a_values, h_values = np.linspace(*box["a"], args.grid_a), np.linspace(*box["h"], args.grid_h)
    print(
        f"machine: {os.cpu_count()} cores; physics {physics_hash}; grid a {box['a']} x {args.grid_a}, h {box['h']} x "
        f"{args.grid_h}"
    )
    print(f"{'object':18s} {'F N':>4s} {'a mm':>5s} {'h mm':>5s} {'w_G':>6s} {'best h <= 16':>13s}  bounds hit")
    counts = {"a low": 0, "a high": 0, "h low": 0, "h high": 0, "none feasible": 0, "total": 0}
    rows = []
    for name, obj in load_library().items():
        for F in args.forces:
            q = fe_quality_map(
                obj,
                F,
                a_values,
                h_values,
                material=material,
                geometry=geometry,
                grasp=grasp,
                n_jobs=args.jobs,
                progress=False,
            )
            counts["total"] += 1
            if not np.any(q > 0):
                counts["none feasible"] += 1
                print(f"{name:18s} {F:4.1f}   no feasible design")
                continue
            i, j = np.unravel_index(int(np.argmax(q)), q.shape)
            a, h = a_values[i], h_values[j]
            old_box = h_values <= OLD_H_HIGH + 1e-9
            best_old = f"{q[:, old_box].max():13.3f}" if old_box.any() else f"{'-':>13s}"
            hits = []
            for key, value, (lo, hi) in (("a", a, box["a"]), ("h", h, box["h"])):
                if np.isclose(value, lo):
                    hits.append(f"{key} low")
                if np.isclose(value, hi):
                    hits.append(f"{key} high")
            for hit in hits:
                counts[hit] += 1
            print(f"{name:18s} {F:4.1f} {a:5.2f} {h:5.1f} {q[i, j]:6.3f} {best_old}  {', '.join(hits)}")
            rows.append(
                {
                    "object": name,
                    "F": F,
                    "a": float(a),
                    "h": float(h),
                    "quality": float(q[i, j]),
                    "best_h_le_16": float(q[:, old_box].max()) if old_box.any() else None,
                    "bounds": hits,
                }
            )
    print("counts:", counts)
    write_json(
        args.json,
        {"physics_hash": physics_hash, "box": box, "grid": [args.grid_a, args.grid_h], "rows": rows, "counts": counts},
    )


if __name__ == "__main__":
    main()

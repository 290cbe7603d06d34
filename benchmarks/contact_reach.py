"""How far the front flank slides along the object as it wraps: what `contact_reach` must cover.

    python benchmarks/contact_reach.py [--n 48] [--force 7.0]

Presses Sobol cases of the dataset's box to `--force` (above the force range, near the capacity
probe's ceiling) and prints, over the flank nodes nearest the points in contact, the largest
height change |u_y| (median and max over the cases). Contact points are laid out per element from
the object's shape within `contact_reach` (20 mm) of the element's undeformed heights, so this
must stay below it. Then the same cases with the uniform finest spacing everywhere, for how much
the per-element layout changes the results.
"""

from __future__ import annotations

import argparse

import numpy as np
from _cases import sobol_cases

from surrogate import FingerGeometry, FinRayDesign, Superquadric, simulate_grasp
from surrogate.simulate import contact_spacing


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=48)
    parser.add_argument("--force", type=float, default=7.0)
    parser.add_argument("--seed", type=int, default=5)
    args = parser.parse_args()
    t = FingerGeometry().t
    slides, dq, dflank = [], [], []
    for c in sobol_cases(args.n, args.seed):
        design, obj = FinRayDesign(c["a"], c["h"]), Superquadric(c["a1"], c["a2"], c["e2"])
        r = simulate_grasp(design, obj, args.force, keep_state=True)
        s = r.state
        active = s.gaps < 0.05
        if active.any():
            front = s.frame.front
            deformed = s.frame.nodes[front] + s.displacements[front, :2]
            nearest = [int(np.argmin(np.linalg.norm(deformed - p, axis=1))) for p in s.contact_points[active]]
            slides.append(float(np.max(np.abs(s.displacements[front[nearest], 1]))))
        fine = simulate_grasp(design, obj, args.force, contact_spacing=contact_spacing(obj, t) / t)
        if r.status == fine.status == "ok":
            dq.append(abs(r.quality - fine.quality))
            dflank.append(float(np.max(np.abs(r.flank - fine.flank))) / r.max_deflection)
    print(f"{args.n} Sobol cases of the dataset's box pressed to {args.force} N:")
    print(f"  height change of flank nodes in contact: median {np.median(slides):.1f} mm, max {np.max(slides):.1f} mm")
    print(
        f"  per-element layout against the finest spacing everywhere ({len(dq)} cases ok in both): "
        f"|quality difference| max {np.max(dq):.1e}, flank difference max {np.max(dflank):.1e} of the deflection"
    )


if __name__ == "__main__":
    main()

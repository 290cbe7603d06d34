"""FE truth for benchmarks/pareto.py: per held-out query, one FE trace per design of the 41 x 41
grid through the query's force band and on to the probe ceiling, cached in data/fe/tpu95a_pareto/.

    python benchmarks/_pareto_truth.py [--queries 8]     # fills the cache (about 2 min a query here)
"""

from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path

import numpy as np

from surrogate._files import atomic_path
from surrogate.baselines import fe_objective_maps
from surrogate.objects import Superquadric
from surrogate.queries import physics
from surrogate.select import load_selector_model
from surrogate.simulate import FE_REVISION

CACHE = Path("data/fe/tpu95a_pareto")
GRID = 41
BAND = (0.7, 1.3)  # the force band of a query: these multiples of its force, inside the force range
BAND_POINTS = 5


def queries(n: int) -> list[dict]:
    """The evaluation's held-out queries (reports/tpu95a/selection.json), the first n."""
    data = json.loads(Path("reports/tpu95a/selection.json").read_text())
    return [e["query"] for e in data["queries"][:n]]


def band(q: dict, force_range: tuple[float, float]) -> tuple[float, float]:
    return max(force_range[0], BAND[0] * q["F"]), min(force_range[1], BAND[1] * q["F"])


def truth(q: dict, meta: dict, n_jobs: int = 2) -> dict[str, np.ndarray]:
    """The cached FE maps of query q (computed when missing); forces: the band's and q's force."""
    material, geometry, grasp = physics(meta)
    lo, hi = band(q, tuple(meta["input_ranges"]["force"]))
    forces = sorted({*np.round(np.linspace(lo, hi, BAND_POINTS), 9).tolist(), float(q["F"])})
    box = meta["input_ranges"]["design"]
    a_values, h_values = np.linspace(*box["a"], GRID), np.linspace(*box["h"], GRID)
    probe = float(meta["capacity_ceiling"])
    key = json.dumps({"q": [q["a1"], q["a2"], q["e2"]], "forces": forces, "grid": GRID, "probe": probe,
                      "box": box, "material": meta["material"], "geometry": meta["geometry"],
                      "grasp": meta.get("grasp", {}), "solver": FE_REVISION}, sort_keys=True)  # fmt: skip
    file = CACHE / f"{hashlib.sha256(key.encode()).hexdigest()[:16]}.npz"
    if not file.exists():
        obj = Superquadric(q["a1"], q["a2"], q["e2"])
        maps = fe_objective_maps(
            obj, forces, a_values, h_values, probe=probe, material=material, geometry=geometry, grasp=grasp,
            n_jobs=n_jobs,
        )  # fmt: skip
        CACHE.mkdir(parents=True, exist_ok=True)
        with atomic_path(file) as tmp:
            np.savez(tmp, a_values=a_values, h_values=h_values, band=np.array([lo, hi]), **maps)
    z = np.load(file)
    return {k: z[k] for k in z.files}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=8)
    parser.add_argument("--model", default="models/tpu95a")
    args = parser.parse_args()
    _, meta = load_selector_model(args.model)
    for q in queries(args.queries):
        t = truth(q, meta)
        print(q["name"], "forces", np.round(t["forces"], 3).tolist(), "designs", t["capacity"].size, flush=True)


if __name__ == "__main__":
    main()

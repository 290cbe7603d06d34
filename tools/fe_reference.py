"""The FE's results on a few fixed presses, kept in tests/fe_reference.json beside the FE revision.

    python tools/fe_reference.py   (after bumping simulate.FE_REVISION, to record the new results)

Datasets, trained models' metadata and the cached FE optima name the FE by its revision
(`simulate.FE_REVISION`, inside every physics hash): a change of the FE's results under the same
revision would mix old rows with new ones, silently. tests/test_fe_revision.py presses these cases
again and holds the results to the recorded ones, to round-off; where they moved, the revision must
move with them. The cases are plain ones, away from limit points and shoulders, where the outcome
does not turn on round-off: a round object, a box-like one and a pointed one, two forces each and
the probe for the capacity.
"""

from __future__ import annotations

import json
from pathlib import Path

from surrogate import FinRayDesign, Superquadric, simulate_forces
from surrogate.simulate import FE_REVISION

REFERENCE = Path(__file__).resolve().parents[1] / "tests" / "fe_reference.json"
PROBE = 7.5  # N, the dataset's probe ceiling (1.5 x the top of the force range)
# (a, h) mm, (a1, a2, e2) mm, forces N
CASES = [
    ((0.8, 10.0), (37.5, 37.5, 1.0), (1.0, 3.0)),
    ((0.5, 20.0), (30.0, 45.0, 0.3), (1.0, 2.5)),
    ((1.2, 6.0), (25.0, 30.0, 1.3), (2.0, 4.0)),
]
FIELDS = ("contact_force", "base_displacement", "max_deflection", "max_stress", "contact_length", "quality")


def press(case: tuple) -> list[dict]:
    """The recorded results of one case: per force its status, scalars and flank, and the capacity."""
    (a, h), (a1, a2, e2), forces = case
    results = simulate_forces(FinRayDesign(a, h), Superquadric(a1, a2, e2), list(forces), probe_force=PROBE)
    return [
        {
            "force": r.force,
            "status": r.status,
            **{k: float(getattr(r, k)) for k in FIELDS},
            "flank": r.flank.round(9).tolist(),
            "capacity": float(r.capacity),
            "capacity_exact": bool(r.capacity_exact),
        }
        for r in results
    ]


def main() -> None:
    record = {"fe_revision": FE_REVISION, "cases": [{"case": list(c), "results": press(c)} for c in CASES]}
    REFERENCE.write_text(json.dumps(record, indent=1) + "\n")
    for c in record["cases"]:
        r = c["results"][-1]
        statuses = [x["status"] for x in c["results"]]
        print(c["case"], statuses, f"capacity {r['capacity']:.4g} N (exact {r['capacity_exact']})")
    print(f"wrote {REFERENCE} (FE revision {FE_REVISION})")


if __name__ == "__main__":
    main()

"""The work of one chunk, run in a worker: one FE trace per case, a result row per force."""

from __future__ import annotations

import numpy as np

from .data import N_STATIONS
from .geometry import FingerGeometry, FinRayDesign
from .materials import Material
from .objects import Superquadric
from .simulate import simulate_forces

__all__ = ["run_chunk"]

_RESULT_FIELDS = (
    "status",
    "reason",
    "contact_force",
    "base_displacement",
    "max_deflection",
    "max_stress",
    "contact_length",
    "quality",
    "raw_winding",
    "max_penetration",
    "iterations",
    "wall_time",
    "capacity",
    "capacity_exact",
)


def run_chunk(
    rows: list[dict],
    material: Material,
    geometry: FingerGeometry,
    grasp: dict,
    physics_hash: str,
    probe_force: float | None = None,
) -> list[dict]:
    """Simulate the cases of one chunk, one FE trace per case_id through all its rows' forces.

    A case that raises is recorded as failed (all its rows), not fatal. probe_force: N; each
    trace keeps closing past its highest force up to it to measure the finger's capacity on the
    object (what the feasibility model learns from); None = do not probe."""
    cases: dict[int, list[dict]] = {}
    for row in rows:
        cases.setdefault(int(row["case_id"]), []).append(row)
    out = []
    for members in cases.values():
        first = members[0]
        done = [dict(r, physics_hash=physics_hash) for r in members]
        try:
            results = simulate_forces(
                FinRayDesign(first["a"], first["h"]),
                Superquadric(first["a1"], first["a2"], first["e2"]),
                [r["F"] for r in members],
                material=material,
                geometry=geometry,
                probe_force=probe_force,
                **grasp,
            )
            for row, r in zip(done, results):
                row.update({k: getattr(r, k) for k in _RESULT_FIELDS})
                row["flank_x"], row["flank_y"] = r.flank[:, 0], r.flank[:, 1]
        except Exception as err:  # noqa: BLE001 - one bad case must never stop a batch
            nan = float("nan")
            for row in done:
                row.update({k: nan for k in _RESULT_FIELDS})
                row.update(
                    status="failed",
                    reason=f"{type(err).__name__}: {err}",
                    quality=0.0,
                    iterations=0,
                    capacity_exact=False,
                )
                row["flank_x"] = row["flank_y"] = np.full(N_STATIONS, nan)
        out.extend(done)
    return out

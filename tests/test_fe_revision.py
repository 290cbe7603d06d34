"""The FE's results on tools/fe_reference.py's presses are those recorded for this FE revision.

Datasets, models and cached optima name the FE by `simulate.FE_REVISION`; results that move under
the same revision would mix with the old ones silently. The tolerances, 1e-4 in w_G, 2e-3 mm on the
flank and 2e-3 of a capacity (the trace's resolution: a limit point moves within it where round-off
turns a step), lie far above round-off and below what a change of the physics does: a modulus 0.1%
higher moves these flanks by 3e-3 to 9e-3 mm.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from surrogate.simulate import FE_REVISION

TOOL = Path(__file__).parents[1] / "tools" / "fe_reference.py"
spec = importlib.util.spec_from_file_location("fe_reference", TOOL)
fe_reference = importlib.util.module_from_spec(spec)
spec.loader.exec_module(fe_reference)
RECORD = json.loads(fe_reference.REFERENCE.read_text())
REFRESH = "then record them: python tools/fe_reference.py"


def test_the_reference_is_of_this_fe_revision():
    assert RECORD["fe_revision"] == FE_REVISION, (
        f"tests/fe_reference.json holds revision {RECORD['fe_revision']}'s results, the FE is revision "
        f"{FE_REVISION}: {REFRESH}"
    )
    assert [c["case"] for c in RECORD["cases"]] == [json.loads(json.dumps(c)) for c in fe_reference.CASES]


@pytest.mark.parametrize("index", range(len(fe_reference.CASES)))
def test_the_fe_gives_the_recorded_results_to_round_off(index):
    recorded = RECORD["cases"][index]["results"]
    pressed = fe_reference.press(fe_reference.CASES[index])
    moved = []
    for old, new in zip(recorded, pressed):
        at = f"F = {old['force']:g} N"
        if new["status"] != old["status"]:
            moved.append(f"{at}: status {old['status']} -> {new['status']}")
        for key, tol in (("quality", 1e-4), ("contact_force", 1e-4 * old["force"])):
            if abs(new[key] - old[key]) > tol:
                moved.append(f"{at}: {key} {old[key]:.6g} -> {new[key]:.6g}")
        for key in ("max_stress", "max_deflection", "base_displacement"):
            if abs(new[key] - old[key]) > 2e-4 * max(abs(old[key]), 1e-9):
                moved.append(f"{at}: {key} {old[key]:.6g} -> {new[key]:.6g}")
        flank = float(np.abs(np.asarray(new["flank"]) - np.asarray(old["flank"])).max())
        if flank > 2e-3:
            moved.append(f"{at}: the flank by up to {flank:.3g} mm")
        capacity_moved = abs(new["capacity"] - old["capacity"]) > 2e-3 * old["capacity"]
        if new["capacity_exact"] != old["capacity_exact"] or capacity_moved:
            moved.append(f"{at}: capacity {old['capacity']:.5g} -> {new['capacity']:.5g} N")
    assert not moved, (
        f"case {fe_reference.CASES[index]}: the FE's results moved beyond round-off ({'; '.join(moved)}): "
        f"bump simulate.FE_REVISION (the datasets and cached optima of revision {FE_REVISION} are not this "
        f"FE's), {REFRESH}"
    )

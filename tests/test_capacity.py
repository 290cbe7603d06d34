"""The capacity against the closing curve itself: F(delta) marched with the closing held, in steps of
0.02 mm, through the top. The trace's capacity must be that curve's top, or its force where the
stroke ends."""

import numpy as np
import pytest

from surrogate import FinRayDesign, simulate_grasp
from surrogate.fe._fold import closing_curve
from surrogate.fe.touch import first_touch
from surrogate.simulate import closing_newton

SOFT, FORCE = FinRayDesign(0.5, 12.0), 6.0  # collapses on the can near 2.5 N
STEP = 0.02  # mm


@pytest.fixture(scope="module")
def collapse(can):
    """The soft finger pushed past its collapse on the can, on the real law all the way, and its closing curve."""
    r = simulate_grasp(SOFT, can, FORCE, path_smoothing=1.0, keep_state=True)
    solver = closing_newton(SOFT, can, FORCE)  # the real law, as the trace's
    u, delta = r.state.displacements.reshape(-1), r.base_displacement
    return r, solver, closing_curve(solver, u, delta, 1e-8 * FORCE, 2.0 * FORCE / solver.contact.penalty, STEP)


def test_the_capacity_is_the_top_of_the_closing_curve(collapse):
    r, _, curve = collapse
    assert r.status == "overshot" and "limit point" in r.reason and r.capacity_exact
    top = curve[:, 1].max()
    assert curve[0, 1] < top > curve[-1, 1]  # the march went over the top
    # The marched top lies a hair under the real one (the curve is flat there): within 1e-4.
    assert r.capacity == pytest.approx(top, rel=1e-4) and r.capacity >= top * (1 - 1e-6)


def test_the_stroke_ending_before_the_top_caps_the_capacity_at_the_force_there(can, collapse):
    _, solver, curve = collapse
    touch = first_touch(solver.st, solver.contact)
    end = curve[np.argmax(curve[:, 1]), 0] - 0.3  # the stroke ends 0.3 mm short of the top
    r = simulate_grasp(SOFT, can, FORCE, path_smoothing=1.0, max_delta=end - touch)
    assert r.status == "overshot" and "stroke limit" in r.reason and r.capacity_exact
    assert r.capacity == pytest.approx(np.interp(end, curve[:, 0], curve[:, 1]), rel=1e-3)

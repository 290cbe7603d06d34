"""simulate_grasp against exact requirements: equilibrium, force, penetration, mesh convergence,
the fin-ray effect and the shape of the design map."""

import numpy as np
import pytest

from surrogate import (
    TPU95A,
    FingerGeometry,
    FinRayDesign,
    Superquadric,
    simulate_forces,
    simulate_grasp,
    winding_number,
)
from surrogate.fe._fold import closing_curve
from surrogate.fe._path import Trace
from surrogate.simulate import closing_newton

CASES = {
    "can": (Superquadric(37.5, 37.5, 1.0), FinRayDesign(1.0, 13.0), 3.0),
    "box": (Superquadric(20.0, 40.0, 0.2), FinRayDesign(0.8, 6.0), 3.0),
    "pointed": (Superquadric(45.0, 25.0, 1.5), FinRayDesign(0.6, 4.0), 1.0),
}


@pytest.fixture(scope="module")
def grasps():
    return {name: simulate_grasp(d, obj, F, keep_state=True) for name, (obj, d, F) in CASES.items()}


@pytest.mark.parametrize("name", sorted(CASES))
def test_target_force_penetration_and_outputs(grasps, name):
    r = grasps[name]
    obj, design, F = CASES[name]
    t = FingerGeometry().t
    assert r.status == "ok", r.reason
    assert r.contact_force == pytest.approx(F, rel=5e-3)
    assert r.max_penetration < 0.01 * t
    assert r.flank.shape == (64, 2)
    assert r.flank[0] == pytest.approx([0.0, 0.0])  # base to tip, finger frame
    assert r.contact_length > 0 and r.max_deflection > 0 and r.base_displacement > 0
    assert r.quality == pytest.approx(2 * abs(r.raw_winding))
    assert r.iterations > 0 and r.wall_time > 0


@pytest.mark.parametrize("name", sorted(CASES))
def test_base_reactions_balance_the_contact_forces(grasps, name):
    st = grasps[name].state
    x = st.frame.nodes + st.displacements[:, :2]
    R = st.reactions
    f, p = st.contact_forces, st.contact_points
    force = R[:, :2].sum(axis=0) + f.sum(axis=0)
    moment = np.sum(x[:, 0] * R[:, 1] - x[:, 1] * R[:, 0] + R[:, 2]) + np.sum(p[:, 0] * f[:, 1] - p[:, 1] * f[:, 0])
    scale = np.abs(f).sum()
    assert np.linalg.norm(force) <= 1e-6 * scale
    assert abs(moment) <= 1e-6 * scale * 100.0  # N*mm over a 100 mm finger


@pytest.mark.parametrize("name", sorted(CASES))
def test_halving_the_elements_moves_the_flank_by_under_half_a_percent(grasps, name):
    obj, design, F = CASES[name]
    g = FingerGeometry()
    fine = simulate_grasp(design, obj, F, geometry=FingerGeometry(element_size=g.element_size / 2))
    coarse = grasps[name]
    assert fine.status == "ok"
    assert np.max(np.linalg.norm(coarse.flank - fine.flank, axis=1)) < 5e-3 * fine.max_deflection
    assert coarse.quality == pytest.approx(fine.quality, rel=5e-3)


def test_the_flank_wraps_around_the_object_more_as_the_force_grows(can):
    design = FinRayDesign(1.0, 13.0)
    results = [simulate_grasp(design, can, F, keep_state=True) for F in (0.5, 1.5, 3.0)]
    assert [r.status for r in results] == ["ok"] * 3
    qualities = [r.quality for r in results]
    assert qualities[0] < qualities[1] < qualities[2]
    # Fin-ray effect: above and below the contact the flank bends back towards the object, so
    # the pushed-in flank is concave around it (its tip ahead of its most pushed-back point).
    flank = results[-1].flank
    deepest = np.argmin(flank[:, 0])
    assert 5 < deepest < 58
    assert flank[-1, 0] > flank[deepest, 0] + 1.0
    # and the straight flank just touching the object winds less than any of them
    g = FingerGeometry()
    straight = np.column_stack([np.zeros(2), [0.0, g.L]])
    touching = 2 * abs(winding_number(straight, np.array([g.t / 2 + can.a1, g.L / 2])))
    assert touching < qualities[0]


def test_can_at_3N_design_map_has_overshot_and_a_spread_of_feasible_designs(can):
    a_values, h_values = np.linspace(0.4, 1.6, 4), np.linspace(4.0, 16.0, 4)
    results = [simulate_grasp(FinRayDesign(a, h), can, 3.0) for a in a_values for h in h_values]
    statuses = [r.status for r in results]
    assert "overshot" in statuses and "failed" not in statuses
    feasible = np.array([r.quality for r in results if r.status == "ok"])
    assert feasible.max() >= 1.2 * feasible.min()
    for r in results:
        if r.status == "overshot":
            assert r.quality == 0.0 and r.reason and np.isfinite(r.raw_winding)


@pytest.mark.parametrize("fraction", [0.8, 0.95])
def test_the_probe_past_F_measures_the_capacity_that_an_unreachable_force_meets(can, fraction):
    soft = FinRayDesign(0.5, 12.0)
    over = simulate_grasp(soft, can, 6.0)  # more than this finger can bring to bear
    assert over.status == "overshot" and "limit point" in over.reason
    assert over.capacity_exact and 0.3 < over.capacity < 6.0
    F = fraction * over.capacity
    plain = simulate_grasp(soft, can, F)
    probed = simulate_grasp(soft, can, F, probe_force=1.5 * F)
    assert plain.status == probed.status == "ok"
    # Still scored at F: the probe only goes on past it.
    assert probed.quality == plain.quality and np.array_equal(probed.flank, plain.flank)
    assert probed.capacity_exact and probed.capacity == pytest.approx(over.capacity, rel=2e-3)
    assert not plain.capacity_exact and plain.capacity == F  # without a probe: only a lower bound


def test_a_probe_that_reaches_its_force_gives_a_lower_bound(can):
    r = simulate_grasp(FinRayDesign(1.6, 4.0), can, 1.0, probe_force=1.5)
    assert r.status == "ok" and not r.capacity_exact and r.capacity == pytest.approx(1.5)
    with pytest.raises(ValueError, match="force = -1"):
        simulate_grasp(FinRayDesign(1.6, 4.0), can, 1.0, probe_force=-1.0)


def test_one_trace_through_many_forces_matches_each_force_alone(can):
    soft = FinRayDesign(0.5, 12.0)
    over = simulate_grasp(soft, can, 6.0)
    forces = [0.9 * over.capacity, 0.2 * over.capacity, 1.3 * over.capacity, 0.55 * over.capacity]  # any order
    many = simulate_forces(soft, can, forces, probe_force=6.0)
    assert [r.force for r in many] == forces
    for r, F in zip(many, forces):
        alone = simulate_grasp(soft, can, F)
        assert r.status == alone.status
        assert r.capacity_exact and r.capacity == pytest.approx(over.capacity, rel=5e-3)  # shared by the rows
        if F < over.capacity:
            # The penalty is set by the highest force, so the states differ by at most the
            # penetration allowance (1% of t); the flank and the quality agree far closer.
            assert r.status == "ok" and r.contact_force == pytest.approx(F, rel=1e-6)
            assert np.max(np.abs(r.flank - alone.flank)) < 1e-2
            assert r.quality == pytest.approx(alone.quality, abs=1e-3)
        else:
            assert r.status == "overshot" and "limit point" in r.reason
    assert len({r.iterations for r in many}) == 1 and many[0].iterations < sum(
        simulate_grasp(soft, can, F).iterations for F in forces
    )


def test_many_forces_bad_input_names_the_value(can):
    for bad, word in [
        ([], "non-empty"),
        (3.0, "non-empty"),
        ([1.0, float("nan")], "forces = nan"),
        ([0.0], "forces = 0"),
    ]:
        with pytest.raises(ValueError, match=word):
            simulate_forces(FinRayDesign(1.0, 10.0), can, bad)


def test_stress_over_the_allowed_limit_is_overshot(can):
    r = simulate_grasp(FinRayDesign(1.0, 13.0), can, 3.0, safety_factor=10.0)
    assert r.status == "overshot" and "stress" in r.reason
    assert r.quality == 0.0 and r.raw_winding != 0.0


def test_a_case_that_cannot_converge_is_failed_not_raised(can):
    r = simulate_grasp(FinRayDesign(1.0, 13.0), can, 3.0, max_iter=1)
    assert r.status == "failed"
    assert "converge" in r.reason
    assert r.quality == 0.0


@pytest.mark.parametrize(
    "kwargs, word",
    [
        (dict(force=0.0), "force = 0.0 N"),
        (dict(force=float("nan")), "force = nan"),
        (dict(force=-2.0), "force = -2.0"),
        (dict(gap=-1.0), "gap"),
        (dict(grasp_height=150.0), "grasp_height"),
        (dict(bogus=1), "unknown options"),
        (dict(safety_factor=0.5), "safety_factor"),
    ],
)
def test_bad_input_raises(can, kwargs, word):
    args = dict(design=FinRayDesign(1.0, 13.0), obj=can, force=3.0) | kwargs
    with pytest.raises(ValueError, match=word):
        simulate_grasp(**args)


def test_wrong_types_raise(can):
    with pytest.raises(ValueError, match="FinRayDesign"):
        simulate_grasp((1.0, 13.0), can, 3.0)
    with pytest.raises(ValueError, match="Superquadric"):
        simulate_grasp(FinRayDesign(1.0, 13.0), (37.5, 37.5, 1.0), 3.0)


def test_a_shoulder_in_the_closing_curve_is_passed_or_its_limit_point_never_a_failure():
    """Near 4.87 N this finger's closing curve (the closing held) flattens into a shoulder, flat to
    0.1% over 0.4 mm, then rises again to 8.3 N; its stiffness jitters there as contact points enter.
    Whether a trace to 4.98 N stops at the shoulder turns on round-off (an a of 0.8705 or 0.8715 mm,
    or a force of 4.95 or 5.01 N, flips it either way), but it must not fail: it stops at a limit
    point at the shoulder's force, or it reaches 4.98 N where the curve dipped by less than the
    trace's resolution."""
    design, obj, force = FinRayDesign(0.871, 12.875), Superquadric(31.04, 45.33, 1.388), 4.98
    r = simulate_grasp(design, obj, force)
    below = simulate_grasp(design, obj, 4.6, keep_state=True)
    solver = closing_newton(design, obj, force)  # the real law, which the capacity and the states are on
    tol, cap = 1e-8 * force, 2.0 * force / solver.contact.penalty  # as the trace's Newton
    curve = closing_curve(solver, below.state.displacements.reshape(-1), below.base_displacement, tol, cap, 0.02)
    delta, closing = curve[:, 0], curve[:, 1]
    assert closing.max() > 8.0 and np.ptp(closing[(delta > 25.5) & (delta < 25.9)]) < 0.002 * force  # the shoulder
    resolution = Trace.resolution
    if r.status == "overshot":
        assert "limit point" in r.reason and r.capacity_exact
        shoulder = closing[delta <= r.base_displacement + 0.5].max()
        assert r.capacity == pytest.approx(shoulder, rel=resolution)
    else:
        assert r.status == "ok" and r.contact_force == pytest.approx(force, rel=1e-6)
        passed = closing[delta <= r.base_displacement]
        assert np.max(np.maximum.accumulate(passed) - passed) < resolution * force


def test_a_flank_that_snaps_through_near_its_limit_is_overshot_not_failed():
    """A soft finger on a pointed object (a dataset case): with the real contact law the force
    tops out near 1.74 N where the flank slides past the tip, and the trace must call the force
    beyond it unreachable at that capacity, not a failure of Newton."""
    design, obj = (
        FinRayDesign(0.6350717574357987, 27.859899308532476),
        Superquadric(48.11650444287807, 41.57884891144931, 1.488731525093317),
    )
    forces = [0.6604839037172496 + 0.5625 * k for k in range(8)]  # the case's eight forces
    rows = simulate_forces(design, obj, forces, probe_force=7.5)
    assert [r.status for r in rows] == ["ok", "ok"] + ["overshot"] * 6
    assert all(r.capacity_exact and 1.5 < r.capacity < 1.7854839037172496 for r in rows)


def test_the_last_level_s_correction_re_converges_states_that_needed_a_retrace_before():
    """A dataset case on a pointed object: on FE revision 5 the top three forces' states did not
    re-converge with the real law from the standoff start, and their retraces from the open finger
    took another branch (limits at 2.6-3.0 N below the 3.2 N the trace reached), so those forces
    were failed, their states unknown. Started from the correction the level below them made, they
    re-converge: every force is ok, at its target to Newton's tolerance, and the probe is reached."""
    design = FinRayDesign(0.7519986294209957, 23.59464984945953)
    obj = Superquadric(41.496941703371704, 49.76822267752141, 1.4334917774423956)
    forces = [0.9684708253480494 + 0.5625 * k for k in range(8)]
    rows = simulate_forces(design, obj, forces, probe_force=7.5)
    assert [r.status for r in rows] == ["ok"] * 8
    assert all(r.contact_force == pytest.approx(r.force, rel=1e-8) for r in rows)
    assert all(r.capacity == 7.5 and not r.capacity_exact for r in rows)


def test_a_force_traced_again_with_the_real_law_lands_on_its_target_to_newton_s_tolerance():
    """A dataset case on a pointed object whose top four states do not re-converge with the real law:
    each of those forces is traced again with it. That trace's states are the results, so it runs to
    Newton's tolerance (1e-8 of the force): on FE revision 5 it ran to the path's (1e-4), the 2.96 and
    3.52 N rows stood 1e-5 off their targets, and the 4.08 and 4.65 N retraces stepped across the
    limit near 4.05 N that the real law meets."""
    design = FinRayDesign(1.2473245453089477, 26.119944097474217)
    obj = Superquadric(46.58016670960933, 47.50507552176714, 1.3437792664393782)
    rows = simulate_forces(design, obj, [0.7092934777028859 + 0.5625 * k for k in range(8)], probe_force=7.5)
    assert [r.status for r in rows] == ["ok"] * 6 + ["overshot"] * 2
    assert all(abs(r.contact_force / r.force - 1) <= 1e-8 for r in rows[:6])
    assert all(r.capacity_exact and 4.0 < r.capacity < 4.084 for r in rows)


def test_a_smoother_path_re_converges_each_force_in_two_tightenings_to_its_target():
    """path_smoothing 10 tightens the law twice (by sqrt(10) each) at every level; the last level's
    correction starts the first tightening, where it was measured from, and each force lands on its
    target to Newton's tolerance as with the default path."""
    rows = simulate_forces(
        FinRayDesign(1.0, 13.0),
        Superquadric(37.5, 37.5, 1.0),
        [1.0, 2.0, 3.0, 4.0],
        probe_force=7.5,
        path_smoothing=10.0,
    )
    assert [r.status for r in rows] == ["ok"] * 4
    assert all(abs(r.contact_force / r.force - 1) <= 1e-8 for r in rows)


def test_a_retrace_that_meets_a_limit_the_trace_passed_leaves_that_force_failed_and_the_capacity():
    """`_real_limit` on the PressResults of a real trace: a real-law retrace of one force that
    meets a limit below a force the trace reached (re-converged) took another branch, so that force
    is failed, not over-shot, and the capacity stays the trace's; a retrace whose limit lies above
    every reached force lowers a bounded capacity to that limit, exact."""
    from dataclasses import replace

    from surrogate.fe.closing import _real_limit
    from surrogate.placement import Closing, grasp_height
    from surrogate.simulate import GraspOptions, build_frame

    design, obj, g, opts = FinRayDesign(1.0, 13.0), Superquadric(37.5, 37.5, 1.0), FingerGeometry(), GraspOptions()
    closing = Closing.placed(build_frame(design, g), TPU95A, obj, g, opts, grasp_height(g, opts), None)
    low, mid, high = closing.trace([1.0, 2.0, 3.0])[0]
    assert [r.status for r in (low, mid, high)] == ["ok"] * 3
    over = replace(mid, status="unreachable", reason="limit point")  # what the retrace of 2 N returned

    by_level = {1.0: low, 2.0: over, 3.0: high}
    assert _real_limit(by_level, [(2.0, 1.8)], 7.5, False) == (7.5, False)
    assert by_level[2.0].status == "failed" and "retrace met a limit at 1.8 N" in by_level[2.0].reason
    assert by_level[1.0] is low and by_level[3.0] is high

    by_level = {1.0: low, 2.0: over}
    assert _real_limit(by_level, [(2.0, 1.8)], 7.5, False) == (1.8, True)
    assert by_level[2.0] is over


def test_a_failed_increment_is_never_tried_again_unchanged(monkeypatch):
    """A dataset case whose probe fails from 4.96 N straight to the 7.5 N ceiling: the increment,
    clipped to land on the ceiling, spans less than the trace's increment, and halving that alone
    tried the same increment (the same start, the same target, so the same failure) twice more."""
    from surrogate.fe._path import Trace

    tried: list[tuple[float, float, bool]] = []
    increment = Trace._increment

    def watched(self, target, cap):
        out = increment(self, target, cap)
        tried.append((self.levels[-1], target, out[1]))
        return out

    monkeypatch.setattr(Trace, "_increment", watched)
    design, obj = FinRayDesign(1.0427184354513885, 9.855568815022707), Superquadric(44.50206, 23.72643, 1.391846)
    rows = simulate_forces(design, obj, [2.7076 + 0.5625 * k for k in range(-3, 5)], probe_force=7.5)
    assert all(r.status == "ok" for r in rows)
    failed = [(level, target) for level, target, ok in tried if not ok]
    assert failed, "the probe no longer fails an increment here: pick another case"
    repeats = [a for a, b in zip(tried, tried[1:]) if not a[2] and a[:2] == b[:2]]
    assert not repeats

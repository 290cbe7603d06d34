"""The refined beam (rigid end zones, Timoshenko shear, the wide-strip law) against exact answers."""

import math

import numpy as np
import pytest

from surrogate import Frame, Material, solve_frame
from surrogate.fe.beam import SHEAR_FACTOR, Sections, element_state
from surrogate.fe.strip import MIN_ASPECT, strip_coefficient, strip_factor, strip_law

TPU = Material("TPU-like", E=26.0, nu=0.48, yield_strength=1e9, breaking_strength=1e9)


def cantilever(n_el: int = 40, L: float = 50.0, t: float = 1.5, b: float = 20.0, **frame_options) -> Frame:
    nodes = np.column_stack([np.linspace(0, L, n_el + 1), np.zeros(n_el + 1)])
    elements = np.column_stack([np.arange(n_el), np.arange(1, n_el + 1)])
    return Frame(nodes, elements, np.full(n_el, t), b, front=np.arange(n_el + 1), base=np.array([0]), **frame_options)


def tip_load(frame: Frame, P: float) -> np.ndarray:
    loads = np.zeros((len(frame.nodes), 3))
    loads[-1, 1] = P
    return loads


def test_a_hand_built_frame_is_the_classic_centre_line_frame():
    frame = cantilever(4)
    assert not frame.shear and not frame.strip
    assert np.array_equal(frame.offsets, np.zeros((4, 2)))


def test_timoshenko_cantilever_adds_the_shear_deflection_exactly():
    """Tip deflection P L^3 / (3 EI) + P L / (k G A): the element is exact for any length."""
    L, t, b = 10.0, 2.0, 20.0  # stubby, so that shear is 10% of the deflection
    EI, GA = TPU.E * b * t**3 / 12, TPU.G * b * t
    P = 1e-6 * EI / L**2
    for n_el in (1, 4):
        result = solve_frame(
            cantilever(n_el, L, t, b, shear=True), TPU, tip_load(cantilever(n_el, L, t, b), P), steps=1
        )
        assert result.displacements[-1, 1] == pytest.approx(P * L**3 / (3 * EI) + P * L / (SHEAR_FACTOR * GA), rel=1e-5)
    euler = solve_frame(cantilever(4, L, t, b), TPU, tip_load(cantilever(4, L, t, b), P), steps=1)
    assert euler.displacements[-1, 1] == pytest.approx(P * L**3 / (3 * EI), rel=1e-5)


def test_a_rigid_end_zone_at_the_root_shortens_the_flexible_cantilever():
    """A zone e at the clamp leaves a cantilever of length L - e: tip deflection P (L - e)^3 / (3 EI)."""
    L, t, b, e, n_el = 50.0, 1.5, 20.0, 1.5, 25
    EI = TPU.E * b * t**3 / 12
    offsets = np.zeros((n_el, 2))
    offsets[0, 0] = e
    frame = cantilever(n_el, L, t, b, offsets=offsets)
    P = 1e-6 * EI / L**2
    result = solve_frame(frame, TPU, tip_load(frame, P), steps=1)
    assert result.displacements[-1, 1] == pytest.approx(P * (L - e) ** 3 / (3 * EI), rel=1e-5)
    assert result.displacements[-1, 2] == pytest.approx(P * (L - e) ** 2 / (2 * EI), rel=1e-5)


def test_a_rigid_zone_at_the_tip_carries_the_load_as_a_rigid_arm_at_large_rotation():
    """A zone at the loaded end of a cantilever in pure bending stays straight and tangent to the arc."""
    L, t, b, e, n_el = 50.0, 1.5, 20.0, 2.0, 20
    EI = TPU.E * b * t**3 / 12
    offsets = np.zeros((n_el, 2))
    offsets[-1, 1] = e
    frame = cantilever(n_el, L, t, b, offsets=offsets)
    M = 0.5 * np.pi * EI / (L - e)  # a quarter circle over the flexible length
    loads = np.zeros((n_el + 1, 3))
    loads[-1, 2] = M
    result = solve_frame(frame, TPU, loads, steps=8)
    R = EI / M
    arc_end = np.array([R, R])  # a quarter circle from (0, 0), tangent along +x, centre (0, R)
    tip = frame.nodes[-1] + result.displacements[-1, :2]
    assert result.displacements[-1, 2] == pytest.approx(np.pi / 2, rel=1e-6)
    assert np.allclose(tip, arc_end + [0.0, e], atol=2e-3 * L)


def test_the_strip_law_bends_an_end_moment_into_its_own_circle():
    """Under an end moment M the curvature solves E I kappa f(b^2 kappa / t) = M, exactly."""
    L, t, b = 100.0, 1.5, 20.0
    EI = TPU.E * b * t**3 / 12
    frame = cantilever(50, L, t, b, strip=True)
    kappa = 1.0 / 40.0  # R = 40 mm, beta = 6.7: about 15% stiffer than E I
    f, _ = strip_factor(b**2 * kappa / t, TPU.nu)
    loads = np.zeros((51, 3))
    loads[-1, 2] = EI * kappa * f[0]
    result = solve_frame(frame, TPU, loads, steps=8)
    assert result.converged
    assert result.displacements[-1, 2] == pytest.approx(kappa * L, rel=1e-8)
    assert f[0] == pytest.approx(1.15, abs=0.02)


def test_the_strip_law_limits_and_its_tangent():
    nu = 0.48
    f, f_t = strip_factor(np.array([0.0, 1e-3, 1e4]), nu)
    assert f[0] == f_t[0] == 1.0
    c = math.sqrt(3 * (1 - nu**2)) / 4  # mu^2 = c beta
    # the stiffening starts at beta^2: nu^2 / (1 - nu^2) * 8 mu^4 / 45
    assert f[1] - 1 == pytest.approx(nu**2 / (1 - nu**2) * 8 * (c * 1e-3) ** 2 / 45, rel=1e-6)
    assert f[2] == pytest.approx(1 / (1 - nu**2), rel=0.01)  # a wide strip: plate stiffness
    beta = np.linspace(0.01, 80.0, 400)
    f, f_t = strip_factor(beta, nu)
    moment = beta * f  # d(beta f)/d(beta) = f_t
    assert np.allclose(np.gradient(moment, beta)[1:-1], f_t[1:-1], rtol=2e-3)
    assert np.all(np.diff(f) > 0)
    # the series, closed form and asymptote agree where they meet (mu = 0.5 and 15)
    for mu in (0.5, 15.0):
        lo, hi = strip_law(mu**2 / c * (1 - 1e-9), c, nu), strip_law(mu**2 / c * (1 + 1e-9), c, nu)
        assert lo == pytest.approx(hi, rel=1e-8)


def test_the_strip_law_is_off_for_shallow_members():
    c = strip_coefficient(20.0, np.array([1.0, 20.0 / MIN_ASPECT * 1.01]), 0.48)
    assert c[0] > 0 and c[1] == 0


@pytest.mark.parametrize("shear, strip, zones", [(False, False, (0.0, 0.0)), (True, True, (0.3, 0.2))])
def test_element_tangent_is_the_derivative_of_its_forces(shear, strip, zones, rng):
    nodes = np.array([[0.0, 0.0], [2.3, 0.7]])
    elements = np.array([[0, 1]])
    sec = Sections.of(
        nodes, elements, np.array([0.8]), 20.0, TPU.E, TPU.nu, offsets=np.array([zones]), shear=shear, strip=strip
    )
    for _ in range(3):
        u = rng.normal(size=(2, 3)) * [0.3, 0.3, 0.4]
        es = element_state(nodes, elements, sec, u)
        h, numeric = 1e-6, np.zeros((6, 6))
        for a in range(6):
            du = np.zeros(6)
            du[a] = h
            plus = element_state(nodes, elements, sec, u + du.reshape(2, 3)).force[0]
            minus = element_state(nodes, elements, sec, u - du.reshape(2, 3)).force[0]
            numeric[:, a] = (plus - minus) / (2 * h)
        assert np.allclose(es.stiffness[0], numeric, atol=1e-7 * np.abs(numeric).max())
        # the element is in equilibrium by itself: no net force or moment
        f, x = es.force[0], nodes + u[:, :2]
        assert abs(f[0] + f[3]) < 1e-12 and abs(f[1] + f[4]) < 1e-12
        moment = f[2] + f[5] + x[0, 0] * f[1] - x[0, 1] * f[0] + x[1, 0] * f[4] - x[1, 1] * f[3]
        assert abs(moment) < 1e-10 * np.abs(f).max()


def test_bad_frame_options_raise():
    with pytest.raises(ValueError, match="offsets of shape"):
        cantilever(4, offsets=np.zeros((3, 2)))
    with pytest.raises(ValueError, match="offsets must be"):
        cantilever(4, offsets=-np.ones((4, 2)))
    with pytest.raises(ValueError, match="90%"):
        cantilever(4, L=10.0, offsets=np.full((4, 2), 1.2))
    with pytest.raises(ValueError, match="shear"):
        cantilever(4, shear=1)


def test_a_rigid_end_zone_is_rigid_in_bending_only_the_member_stretches_through_it():
    """Along its axis a joint stretches with the member through it: extension P L / (E A) as without zones."""
    L, t, b, n_el = 20.0, 1.5, 20.0, 8
    offsets = np.zeros((n_el, 2))
    offsets[0, 0] = offsets[-1, 1] = 1.0
    frame = cantilever(n_el, L, t, b, offsets=offsets)
    P = 1e-3
    loads = np.zeros((n_el + 1, 3))
    loads[-1, 0] = P
    result = solve_frame(frame, TPU, loads, steps=1)
    assert result.displacements[-1, 0] == pytest.approx(P * L / (TPU.E * b * t), rel=1e-6)

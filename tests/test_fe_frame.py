"""The co-rotational beam against exact answers: the large-deflection elastica and linear theory."""

import numpy as np
import pytest

from surrogate import Frame, Material, solve_frame

STEEL_LIKE = Material("test", E=1000.0, nu=0.3, yield_strength=1e9, breaking_strength=1e9)

# Bisshopp & Drucker (1945): alpha = P L^2 / EI -> (delta_v / L, (L - x_tip) / L); ../shared/REFERENCES.md
ELASTICA = {1: (0.30172, 0.05643), 2: (0.49346, 0.16064), 5: (0.71379, 0.38763), 10: (0.81061, 0.55500)}


def cantilever(n_el: int = 50, L: float = 100.0, t: float = 1.0, b: float = 10.0) -> Frame:
    nodes = np.column_stack([np.linspace(0, L, n_el + 1), np.zeros(n_el + 1)])
    elements = np.column_stack([np.arange(n_el), np.arange(1, n_el + 1)])
    return Frame(nodes, elements, np.full(n_el, t), b, front=np.arange(n_el + 1), base=np.array([0]))


@pytest.mark.parametrize("alpha", sorted(ELASTICA))
def test_cantilever_matches_the_elastica(alpha):
    L, t, b = 100.0, 1.0, 10.0  # L / t = 100
    frame = cantilever(50, L, t, b)
    EI = STEEL_LIKE.E * b * t**3 / 12
    loads = np.zeros((51, 3))
    loads[-1, 1] = alpha * EI / L**2
    result = solve_frame(frame, STEEL_LIKE, loads, steps=10)
    assert result.converged
    ux, uy = result.displacements[-1, :2]
    dv, shortening = ELASTICA[alpha]
    assert uy / L == pytest.approx(dv, rel=2e-3)
    assert -ux / L == pytest.approx(shortening, rel=2e-3)
    # the support carries the whole load
    assert result.reactions[0, 1] == pytest.approx(-loads[-1, 1], rel=1e-8)


def _small_tip_load() -> tuple:
    """The 100 mm cantilever (1 x 10 mm section) under a tip load small enough for linear theory:
    (result, P N, L mm, t mm, b mm, EI N mm^2)."""
    L, t, b = 100.0, 1.0, 10.0
    EI = STEEL_LIKE.E * b * t**3 / 12
    P = 1e-4 * EI / L**2
    loads = np.zeros((51, 3))
    loads[-1, 1] = P
    return solve_frame(cantilever(), STEEL_LIKE, loads, steps=1), P, L, t, b, EI


def test_small_load_matches_linear_beam_theory():
    result, P, L, _, _, EI = _small_tip_load()
    assert result.displacements[-1, 1] == pytest.approx(P * L**3 / (3 * EI), rel=1e-4)
    assert result.displacements[-1, 2] == pytest.approx(P * L**2 / (2 * EI), rel=1e-4)


def test_end_moment_bends_into_a_circle():
    """A pure end moment M gives a circular arc of radius EI / M: exact for the co-rotational beam."""
    L, t, b = 100.0, 1.0, 10.0
    EI = STEEL_LIKE.E * b * t**3 / 12
    M = np.pi * EI / L  # half a circle
    loads = np.zeros((51, 3))
    loads[-1, 2] = M
    result = solve_frame(cantilever(), STEEL_LIKE, loads, steps=8)
    R = EI / M
    tip = np.array([L, 0.0]) + result.displacements[-1, :2]
    assert np.allclose(tip, [0.0, 2 * R], atol=2e-3 * L)
    assert result.displacements[-1, 2] == pytest.approx(np.pi, rel=1e-6)


def test_stress_is_bending_stress_at_the_root():
    result, P, L, t, b, _ = _small_tip_load()
    assert result.stress[0] == pytest.approx(6 * P * L / (b * t**2), rel=1e-3)


def test_bad_loads_and_steps():
    frame = cantilever(4)
    with pytest.raises(ValueError, match="loads of shape"):
        solve_frame(frame, STEEL_LIKE, np.zeros((4, 3)))
    with pytest.raises(ValueError, match="NaN"):
        solve_frame(frame, STEEL_LIKE, np.full((5, 3), np.nan))
    with pytest.raises(ValueError, match="steps"):
        solve_frame(frame, STEEL_LIKE, np.zeros((5, 3)), steps=0)
    with pytest.raises(ValueError, match="fixed"):
        solve_frame(frame, STEEL_LIKE, np.zeros((5, 3)), fixed=np.array([], dtype=int))


def test_the_banded_solve_matches_a_dense_one_with_or_without_positive_definiteness():
    """The band keeps the upper triangle of a symmetric matrix; a Cholesky solves it, and the
    pivoted LU takes over where the matrix is indefinite (past a bifurcation)."""
    from surrogate.fe.assembly import one_blas_thread
    from surrogate.fe.solver import Structure

    st = Structure(cantilever(20), STEEL_LIKE)
    u = np.zeros((st.n_nodes, 3))
    u[:, 1] = np.linspace(0.0, 30.0, st.n_nodes) ** 2 / 30.0  # a bent state
    u[:, 2] = np.linspace(0.0, 2.0, st.n_nodes)
    ke = st.elements_at(u).stiffness
    asm = st.asm
    rhs = np.random.default_rng(0).normal(size=(asm.n_eq, 2))
    for shift in (0.0, 0.5):
        shifted = ke - shift * np.mean(np.abs(ke)) * np.eye(6)  # shift 0.5: indefinite
        band = asm.matrix(shifted)
        dense = np.zeros((asm.n_eq, asm.n_eq))
        for e, dofs in enumerate(asm.eq[asm.element_dofs]):
            keep = dofs >= 0
            dense[np.ix_(dofs[keep], dofs[keep])] += shifted[e][np.ix_(keep, keep)]
        assert (np.linalg.eigvalsh(dense)[0] < 0) == (shift > 0)
        before = band.copy()
        with one_blas_thread():
            x = asm.solve(band, rhs)
        assert np.allclose(x, np.linalg.solve(dense, rhs), rtol=1e-8, atol=1e-10 * np.abs(x).max())
        assert np.array_equal(band, before)  # the band is left for another solve

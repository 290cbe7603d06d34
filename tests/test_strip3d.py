"""The 3D strip continuum (benchmark reference) on very coarse meshes: kernel, statics, limits."""

from __future__ import annotations

import numpy as np
import pytest

from surrogate.continuum.strip import assemble, bend_strip, strip_mesh
from surrogate.fe.strip import strip_factor


@pytest.mark.parametrize("law", ["svk", "neo-hookean"])
def test_forces_are_the_energy_gradient_and_the_tangent_their_derivative(law):
    m = strip_mesh(20.0, 1.0, 4.0, 2, 2, 2)
    rng = np.random.default_rng(0)
    u = 0.02 * rng.standard_normal(3 * m.X.shape[0])
    du = 1e-6 * rng.standard_normal(u.size)
    lam, mu = 300.0, 9.0
    f, K, _ = assemble(m, u, lam, mu, law)
    fp, _, wp = assemble(m, u + du, lam, mu, law, tangent=False)
    fm, _, wm = assemble(m, u - du, lam, mu, law, tangent=False)
    assert (wp - wm) / 2 == pytest.approx(f @ du, rel=1e-7)
    assert np.linalg.norm((fp - fm) / 2 - K @ du) < 1e-6 * np.linalg.norm(K @ du)
    assert abs(K - K.T).max() < 1e-12 * abs(K).max()


def test_a_strip_without_poisson_effect_bends_with_exactly_e_i():
    # nu = 0: no anticlastic coupling, so M = E I kappa up to O((kappa t)^2)
    res = bend_strip(20.0, 1.5, [200.0], E=26.0, nu=0.0, half_length=5.0, nx=2, ny=2, nz=2)
    assert res.states[0].ratio == pytest.approx(1.0, abs=1e-4)


def test_a_gently_bent_strip_curls_freely_and_stiffens_as_the_plate_strip_law_says():
    t, R = 1.5, 200.0
    s = bend_strip(20.0, t, [R], half_length=5.0, nx=2, ny=4, nz=2).states[0]
    assert s.kappa == pytest.approx(1 / R, rel=1e-6)  # plane end faces: the state is uniform
    assert s.kappa_centre == pytest.approx(s.kappa, rel=1e-3)
    assert np.abs(s.force).max() < 1e-6 * s.moment / t  # pure bending: no net force
    assert s.moment_mid == pytest.approx(s.moment, rel=1e-8)  # the same moment at mid-length
    f = strip_factor(20.0**2 / (R * t), 0.48)[0][0]
    assert 1.005 < s.ratio < 1.03  # 1 + small: far from the wide-strip limit 1 / (1 - nu^2) = 1.30
    assert s.ratio == pytest.approx(f, rel=5e-3)


def test_the_end_conditions_and_radii_are_checked():
    with pytest.raises(ValueError, match="end"):
        bend_strip(20.0, 1.5, [200.0], half_length=5.0, nx=1, ny=2, nz=2, end="clamped")
    with pytest.raises(ValueError, match="decreasing"):
        bend_strip(20.0, 1.5, [50.0, 100.0], half_length=5.0, nx=1, ny=2, nz=2)
    with pytest.raises(ValueError, match="law"):
        bend_strip(20.0, 1.5, [200.0], half_length=5.0, nx=1, ny=2, nz=2, law="mooney")
    with pytest.raises(ValueError, match="thickness"):
        strip_mesh(20.0, 1.5, 5.0, 1, 2, 1)

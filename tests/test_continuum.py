"""The plane continuum reference: exact answers, mesh convergence, and the beam frame against it."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import box
from skfem import FacetBasis, LinearForm, MeshTri, condense, solve

from surrogate import TPU95A, FingerGeometry, FinRayDesign, Material, build_frame
from surrogate.continuum.compare import compare
from surrogate.continuum.linear import (
    basis_of,
    centre_line,
    finger_linear,
    patch_load,
    plane_lame,
    solve_linear,
    stiffness,
)
from surrogate.continuum.mesh import finger_mesh, finger_polygon, load_height, members, mesh_polygon
from surrogate.continuum.nonlinear import internal_force, solve_nonlinear, tangent_stiffness

DESIGNS = [(0.5, 11.0), (0.8, 10.0), (1.6, 5.0)]
GEOMETRY = FingerGeometry()


def strip_mesh(length: float, height: float, size: float) -> MeshTri:
    """A strip [0, length] x [-height/2, height/2] with boundaries "base" (x = 0) and "load" (x = length)."""
    mesh = mesh_polygon(box(0.0, -height / 2, length, height / 2), lambda x: np.full(len(x), size))
    return mesh.with_boundaries({"base": lambda x: np.abs(x[0]) < 1e-9, "load": lambda x: np.abs(x[0] - length) < 1e-9})


def test_pure_bending_of_a_strip_is_reproduced_to_round_off():
    # Plane-stress pure bending has the quadratic displacement u = (k x y, -k (x^2 + nu y^2) / 2):
    # P2 holds it exactly, so the FE answer is exact up to round-off.
    length, height, depth, kappa = 10.0, 1.0, 3.0, 1e-3
    mat = TPU95A
    mesh = strip_mesh(length, height, 0.4)
    basis = basis_of(mesh)
    lam, mu = plane_lame(mat, "stress")
    K = stiffness(basis, lam, mu, depth)

    @LinearForm
    def end_traction(v, w):
        return depth * mat.E * kappa * w.x[1] * v[0]  # sigma_xx = E k y on the face x = length

    f = end_traction.assemble(FacetBasis(mesh, basis.elem, facets=mesh.boundaries["load"]))
    x, y = basis.doflocs
    exact = np.where(np.arange(basis.N) % 2 == 0, kappa * x * y, -0.5 * kappa * (x**2 + mat.nu * y**2))
    fixed = basis.get_dofs("base").all()
    u = solve(*condense(K, f, x=exact, D=fixed))
    assert np.max(np.abs(u - exact)) < 1e-9 * np.max(np.abs(exact))


def test_tip_loaded_strip_matches_timoshenko_beam_theory():
    length, height, depth, force = 20.0, 1.0, 2.0, 1e-4
    mat = TPU95A
    basis, u = solve_linear(strip_mesh(length, height, height / 4), mat, depth, np.array([0.0, -force]))
    tip = centre_line(basis, u, np.array([[length * (1 - 1e-9), 0.0]]))[0, 1]
    EI, kGA = mat.E * depth * height**3 / 12, 5 / 6 * mat.G * depth * height
    expected = -(force * length**3 / (3 * EI) + force * length / kGA)
    assert tip == pytest.approx(expected, rel=5e-3)


@pytest.mark.slow  # a continuum solve of the finger (or a large-deflection one)
def test_large_deflection_strip_matches_the_elastica():
    # Dead tip load with P L^2 / EI = 2: tip deflections (0.49346, 0.16064) L (Bisshopp & Drucker).
    length, height, depth = 20.0, 0.5, 1.0
    mat = Material("stiff", E=1000.0, nu=0.3, yield_strength=1e9, breaking_strength=1e9)
    EI = mat.E * depth * height**3 / 12
    force = 2.0 * EI / length**2
    basis, u, history = solve_nonlinear(
        strip_mesh(length, height, height / 3), mat, depth, np.array([0.0, -force]), steps=4
    )
    tip = centre_line(basis, u, np.array([[length * (1 - 1e-9), 0.0]]))[0]
    assert -tip[1] / length == pytest.approx(0.49346, rel=1e-2)
    assert -tip[0] / length == pytest.approx(0.16064, rel=2e-2)
    assert len(history) == 4 and all(len(norms) <= 10 for norms in history)


def test_svk_tangent_is_the_derivative_of_the_internal_force():
    # An exact (consistent) tangent is what makes Newton converge quadratically.
    mesh = strip_mesh(4.0, 1.0, 0.5)
    basis = basis_of(mesh)
    lam, mu = plane_lame(TPU95A, "stress")
    rng = np.random.default_rng(0)
    x, y = basis.doflocs
    angle = 0.3 * x / 4.0  # a finite rotation along the strip, plus noise: a general state
    comp = np.arange(basis.N) % 2
    u = np.where(comp == 0, x * np.cos(angle) - y * np.sin(angle) - x, x * np.sin(angle) + y * np.cos(angle) - y)
    u += 0.01 * rng.standard_normal(basis.N)
    du = rng.standard_normal(basis.N)
    eps = 1e-6
    numeric = (
        internal_force(basis, u + eps * du, lam, mu, 2.0) - internal_force(basis, u - eps * du, lam, mu, 2.0)
    ) / (2 * eps)
    exact = tangent_stiffness(basis, u, lam, mu, 2.0) @ du
    assert np.linalg.norm(numeric - exact) < 1e-7 * np.linalg.norm(exact)


def test_patch_load_sums_to_the_force_over_the_patch():
    design = FinRayDesign(0.8, 10.0)
    mesh = finger_mesh(design, GEOMETRY, across=2, patch=2.0)
    ends = mesh.p[:, mesh.facets[:, mesh.boundaries["load"]]]
    assert np.allclose(ends[0], GEOMETRY.t / 2)
    assert ends[1].min() == pytest.approx(load_height(design, GEOMETRY) - 1.0)
    assert ends[1].max() == pytest.approx(load_height(design, GEOMETRY) + 1.0)
    f = patch_load(basis_of(mesh), np.array([-0.3, 0.2]))
    assert f[0::2].sum() == pytest.approx(-0.3) and f[1::2].sum() == pytest.approx(0.2)


def test_region_is_the_frame_members_with_their_thickness():
    design = FinRayDesign(0.8, 10.0)
    frame = build_frame(design, GEOMETRY)
    ends = np.array([p for p0, p1, _t in members(design, GEOMETRY)[2:] for p in (p0, p1)])
    gap = np.min(np.linalg.norm(ends[:, None, :] - frame.nodes[None, :, :], axis=2), axis=1)
    assert np.max(gap) < 1e-9  # rib ends are the frame's joint nodes
    poly = finger_polygon(design, GEOMETRY)
    assert poly.bounds[1] == pytest.approx(0.0)
    ribs = len(members(design, GEOMETRY)) - 2
    assert len(poly.interiors) == ribs  # a cell between ribs, and one under the tip
    assert 2 * GEOMETRY.L * GEOMETRY.t < poly.area < 2 * GEOMETRY.L * GEOMETRY.t + ribs * GEOMETRY.W * design.a


@pytest.mark.slow  # a continuum solve of the finger (or a large-deflection one)
def test_refining_the_mesh_changes_the_deflection_less_and_less():
    design = FinRayDesign(0.8, 10.0)
    tops = []
    for across in (2, 3, 4):
        r = finger_linear(design, GEOMETRY, across=across)
        tops.append(np.max(np.linalg.norm(r.displacement, axis=1)))
    changes = np.abs(np.diff(tops)) / tops[-1]
    assert changes[1] < changes[0]
    assert changes[1] < 2e-3


@pytest.fixture(scope="module")
def references():
    """Linear continua of the three designs at 0.005 N, read at the frame's front nodes."""
    return {ah: finger_linear(FinRayDesign(*ah), GEOMETRY, across=3) for ah in DESIGNS}


@pytest.mark.slow  # a continuum solve of the finger (or a large-deflection one)
def test_classic_centre_line_frame_is_too_soft(references):
    # The measurement: +7.7 to +10.1% max deflection, 5.2 to 6.6% RMS.
    for ah, ref in references.items():
        c = compare(FinRayDesign(*ah), GEOMETRY, frame_geometry=GEOMETRY.classic(), reference=ref)
        assert 0.06 < c.max_error < 0.12
        assert 0.04 < c.rms < 0.08


@pytest.mark.slow  # the continuum references of the finger
@pytest.mark.parametrize("ah", DESIGNS)
def test_default_frame_matches_the_continuum(references, ah):
    c = compare(FinRayDesign(*ah), GEOMETRY, reference=references[ah])
    assert abs(c.max_error) <= 0.03
    assert c.rms <= 0.02

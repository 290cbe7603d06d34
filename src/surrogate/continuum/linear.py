"""Linear plane-stress elasticity of the finger on quadratic triangles (scikit-fem).

The stiffness is multiplied by the out-of-plane depth b, so loads are total forces in N, as in
the beam frame. The base edge y = 0 is clamped; a dead force is spread as a uniform traction over
the "load" boundary of the mesh (a patch of the outer front surface).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import spmatrix
from scipy.sparse.linalg import splu
from skfem import Basis, BilinearForm, ElementTriP2, ElementVector, FacetBasis, LinearForm, MeshTri, condense
from skfem.helpers import ddot, sym_grad, trace

from ..geometry import FingerGeometry, FinRayDesign, build_frame
from ..materials import TPU95A, Material
from .mesh import finger_mesh, load_height

__all__ = [
    "plane_lame",
    "basis_of",
    "stiffness",
    "clamped",
    "patch_load",
    "solve_sparse",
    "solve_linear",
    "centre_line",
    "ContinuumResult",
    "flank_heights",
    "probe_points",
    "finger_linear",
]


def plane_lame(material: Material, state: str = "stress") -> tuple[float, float]:
    """Lamé parameters (lambda, mu) of the 2D constitutive law, MPa.

    Args:
        material: E and nu.
        state: "stress" (sigma_zz = 0, a narrow member) or "strain" (eps_zz = 0, a wide plate strip).
    """
    E, nu = material.E, material.nu
    mu = E / (2 * (1 + nu))
    if state == "stress":
        return E * nu / (1 - nu**2), mu
    if state == "strain":
        return E * nu / ((1 + nu) * (1 - 2 * nu)), mu
    raise ValueError(f"state = {state!r}: must be 'stress' or 'strain'")


def basis_of(mesh: MeshTri) -> Basis:
    """Quadratic vector basis on the mesh."""
    return Basis(mesh, ElementVector(ElementTriP2()))


def stiffness(basis: Basis, lam: float, mu: float, depth: float) -> spmatrix:
    """Sparse stiffness matrix (N/mm) of the region as a plate of depth `depth` (mm); lam, mu in MPa."""

    @BilinearForm
    def k(u, v, _):
        e = sym_grad(u)
        return depth * (2 * mu * ddot(e, sym_grad(v)) + lam * trace(e) * trace(sym_grad(v)))

    return k.assemble(basis)


def clamped(basis: Basis, boundary: str = "base") -> np.ndarray:
    """Every dof on the named boundary (both components): the clamp."""
    return basis.get_dofs(boundary).all()


def patch_load(basis: Basis, force: np.ndarray, boundary: str = "load") -> np.ndarray:
    """Load vector (N) of a total force (2,) N spread uniformly over the named boundary's length."""
    facets = basis.mesh.boundaries[boundary]
    fb = FacetBasis(basis.mesh, basis.elem, facets=facets)
    ends = basis.mesh.p[:, basis.mesh.facets[:, facets]]
    length = float(np.linalg.norm(ends[:, 1] - ends[:, 0], axis=0).sum())
    q = np.asarray(force, dtype=float) / length  # N/mm of boundary: the depth is in the stiffness

    @LinearForm
    def f(v, _):
        return q[0] * v[0] + q[1] * v[1]

    return f.assemble(fb)


def solve_sparse(K: spmatrix, f: np.ndarray, fixed: np.ndarray) -> np.ndarray:
    """Solve K u = f with u = 0 on the fixed dofs (sparse LU); returns the full u."""
    u = np.zeros(K.shape[0])
    A, b, _, free = condense(K, f, D=fixed)
    # The matrices are symmetric: an ordering of A + A^T and diagonal pivots halve the fill.
    u[free] = splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode": True}).solve(b)
    return u


def solve_linear(
    mesh: MeshTri, material: Material, depth: float, force: np.ndarray, *, state: str = "stress"
) -> tuple[Basis, np.ndarray]:
    """Displacements (mm) of the clamped region under a total patch force (2,) N.

    Returns:
        the basis and the dof vector u.
    """
    basis = basis_of(mesh)
    lam, mu = plane_lame(material, state)
    u = solve_sparse(stiffness(basis, lam, mu, depth), patch_load(basis, force), clamped(basis))
    return basis, u


def centre_line(basis: Basis, u: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(k, 2) displacement, mm, of the field u at points (k, 2) inside the region, mm."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    return (basis.probes(points.T) @ u).reshape(2, -1).T


@dataclass(frozen=True)
class ContinuumResult:
    """The continuum finger under a dead push along -x.

    Attributes:
        heights: (k,) front-flank heights where the displacement is read, mm.
        displacement: (k, 2) displacement of the front flank centre line x = 0 there, mm.
        y_load: centre of the load patch, mm.
        force: total force magnitude, N.
        dofs: number of unknowns before the clamp.
        residuals: per load step, the Newton residual norms (N) from its first iterate to the
            converged one; empty for the linear solve.
    """

    heights: np.ndarray
    displacement: np.ndarray
    y_load: float
    force: float
    dofs: int
    residuals: tuple[tuple[float, ...], ...] = ()


def flank_heights(design: FinRayDesign, geometry: FingerGeometry) -> np.ndarray:
    """(k,) heights of the beam frame's front-flank nodes, base to tip, mm."""
    frame = build_frame(design, geometry)
    return frame.nodes[frame.front, 1]


def probe_points(heights: np.ndarray, geometry: FingerGeometry) -> np.ndarray:
    """(k, 2) points on the front centre line x = 0 at the heights, nudged off the base and tip edges.

    A point on the region's boundary may miss every element by round-off; 1e-9 L inside is the same
    point for any displacement read there.
    """
    y = np.clip(np.asarray(heights, dtype=float), 1e-9 * geometry.L, geometry.L * (1 - 1e-9))
    return np.column_stack([np.zeros_like(y), y])


def finger_linear(
    design: FinRayDesign,
    geometry: FingerGeometry | None = None,
    material: Material | None = None,
    *,
    force: float = 0.005,
    y_load: float | None = None,
    heights: np.ndarray | None = None,
    across: float = 3.0,
    state: str = "stress",
) -> ContinuumResult:
    """The plane-stress finger pushed along -x at a front-flank patch.

    Args:
        design, geometry: the finger (DESIGN.md's geometry defaults when None).
        material: TPU 95A when None.
        force: total force magnitude, N (> 0), along -x (the object pushes the finger back).
        y_load: load height, snapped to the nearest front-flank frame node (0.55 L when None).
        heights: (k,) heights to read the centre line at, mm; the frame's front nodes when None.
        across: elements across every member (mesh refinement).
        state: "stress" or "strain" (plane_lame).
    """
    g, mat, yc, mesh = pushed_finger(design, geometry, material, force, y_load, across)
    basis, u = solve_linear(mesh, mat, g.b, np.array([-force, 0.0]), state=state)
    return read_flank(basis, u, design, g, heights, yc, force)


def pushed_finger(
    design: FinRayDesign,
    geometry: FingerGeometry | None,
    material: Material | None,
    force: float,
    y_load: float | None,
    across: float,
) -> tuple[FingerGeometry, Material, float, MeshTri]:
    """The finger's defaults filled in, the force checked, the load height snapped and the mesh made.

    Returns (geometry, material, load height mm, mesh with the load patch at that height).
    """
    g = geometry or FingerGeometry()
    mat = material or TPU95A
    if not force > 0:
        raise ValueError(f"force = {force!r} N: must be > 0")
    yc = load_height(design, g, y_load)
    return g, mat, yc, finger_mesh(design, g, across=across, y_load=yc)


def read_flank(
    basis: Basis,
    u: np.ndarray,
    design: FinRayDesign,
    geometry: FingerGeometry,
    heights: np.ndarray | None,
    y_load: float,
    force: float,
    residuals: tuple[tuple[float, ...], ...] = (),
) -> ContinuumResult:
    """The solved field u read on the front centre line (the frame's front-node heights when None)."""
    y = flank_heights(design, geometry) if heights is None else np.asarray(heights, dtype=float)
    points = probe_points(y, geometry)
    return ContinuumResult(y, centre_line(basis, u, points), y_load, float(force), int(basis.N), residuals)

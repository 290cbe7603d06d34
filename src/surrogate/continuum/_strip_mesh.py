"""The quarter strip's triquadratic hexahedron mesh (graded towards the free edge) for `strip`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from skfem import Basis, ElementHex2, MeshHex

__all__ = ["StripMesh", "graded", "strip_mesh"]


@dataclass(frozen=True)
class StripMesh:
    """The quarter strip's mesh and what the solver needs of it.

    Attributes:
        depth, thickness, half_length: b, t, L/2 of the full strip, mm.
        basis: scalar ElementHex2 basis (27 dofs a hex; every dof is a node), 3x3x3 Gauss points.
        X: (n, 3) reference node positions, mm; vector dof 3 a + i is node a's u_i.
        grad: (e, q, 27, 3) shape-function gradients dN/dX at the Gauss points, 1/mm.
        dx: (e, q) Gauss weights times Jacobians, mm^3.
        edofs: (e, 81) the elements' vector dofs, node-major (3 a + i).
    """

    depth: float
    thickness: float
    half_length: float
    basis: Basis
    X: np.ndarray
    grad: np.ndarray
    dx: np.ndarray
    edofs: np.ndarray


def graded(length: float, n: int, ratio: float) -> np.ndarray:
    """(n + 1,) points from 0 to length whose n intervals shrink geometrically towards the far end.

    ratio = first interval / last interval (1: uniform); a graded edge resolves the anticlastic
    boundary layer at the free edge y = b/2 without refining the flat middle.
    """
    if n < 1 or not ratio >= 1.0:
        raise ValueError(f"n = {n}, ratio = {ratio}: need n >= 1 and ratio >= 1")
    q = ratio ** (-1.0 / max(n - 1, 1))
    h = q ** np.arange(n)
    return np.concatenate([[0.0], np.cumsum(h) / h.sum() * length])


def strip_mesh(
    depth: float, thickness: float, half_length: float, nx: int, ny: int, nz: int, edge_ratio: float = 4.0
) -> StripMesh:
    """The quarter strip [0, L/2] x [0, b/2] x [-t/2, t/2] (mm) in nx x ny x nz quadratic hexahedra.

    Args:
        depth, thickness, half_length: b, t, L/2, mm.
        nx, ny, nz: elements along the length (uniform), across the half depth (graded towards the
            free edge by edge_ratio) and through the thickness (uniform; >= 2).
    """
    if not (depth > 0 and thickness > 0 and half_length > 0):
        raise ValueError(f"b, t, L/2 = {depth}, {thickness}, {half_length} mm: must be > 0")
    if nz < 2:
        raise ValueError(f"nz = {nz}: need at least 2 elements through the thickness")
    mesh = MeshHex.init_tensor(
        np.linspace(0.0, half_length, nx + 1),
        graded(depth / 2, ny, edge_ratio),
        np.linspace(-thickness / 2, thickness / 2, nz + 1),
    )
    basis = Basis(mesh, ElementHex2(), intorder=4)  # 3 Gauss points a direction: exact for the linear case
    nloc = basis.element_dofs.shape[0]
    grad = np.stack([basis.basis[a][0].grad for a in range(nloc)], axis=0)  # (27, 3, e, q)
    grad = grad.transpose(2, 3, 0, 1).copy()
    ed = basis.element_dofs.T  # (e, 27)
    edofs = (3 * ed[:, :, None] + np.arange(3)).reshape(ed.shape[0], -1)
    return StripMesh(depth, thickness, half_length, basis, basis.doflocs.T.copy(), grad, basis.dx.copy(), edofs)

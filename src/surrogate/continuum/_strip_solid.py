"""Hyperelastic material laws and the Total-Lagrangian hexahedron kernel and assembly for `strip`."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ._strip_mesh import StripMesh

__all__ = ["LAWS", "material", "element", "assemble"]

_CHUNK = 128  # elements per vectorised kernel call: bounds the (chunk, 27, 6, 81) B-matrix memory

_PAIRS = ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2))  # Voigt order of symmetric (I, J)
LAWS = ("svk", "neo-hookean")


def _voigt(lam: float, mu: float) -> np.ndarray:
    """(6, 6) isotropic elasticity, MPa, for [E11, E22, E33, 2E12, 2E23, 2E13]."""
    D = np.zeros((6, 6))
    D[:3, :3] = lam
    D[np.arange(3), np.arange(3)] += 2 * mu
    D[np.arange(3, 6), np.arange(3, 6)] = mu
    return D


def material(F: np.ndarray, lam: float, mu: float, law: str = "svk"):
    """Second Piola-Kirchhoff stress, its tangent dS/dE and the energy density at gradients F.

    "svk": S = lam tr(E) I + 2 mu E, E = (C - I) / 2.
    "neo-hookean" (compressible): psi = mu/2 (tr C - 3) - mu ln J + lam/2 (ln J)^2.
    Both reduce to linear elasticity with the Lame parameters lam, mu (MPa) at small strain.

    Args:
        F: (..., 3, 3) deformation gradients.
    Returns:
        S (..., 3, 3) MPa; D (6, 6) or (..., 6, 6) MPa in Voigt order; psi (...) MPa.
    """
    eye = np.eye(3)
    C = np.einsum("...ki,...kj->...ij", F, F)
    if law == "svk":
        E = 0.5 * (C - eye)
        trE = np.trace(E, axis1=-2, axis2=-1)
        S = lam * trE[..., None, None] * eye + 2 * mu * E
        return S, _voigt(lam, mu), 0.5 * lam * trE**2 + mu * np.einsum("...ij,...ij->...", E, E)
    if law != "neo-hookean":
        raise ValueError(f"law = {law!r}: must be one of {LAWS}")
    Ci = np.linalg.inv(C)
    lnJ = np.log(np.linalg.det(F))
    S = mu * (eye - Ci) + (lam * lnJ)[..., None, None] * Ci
    row, col = np.array(_PAIRS).T  # the Voigt pairs (I_s, J_s)
    a, b = Ci[..., row, :][..., :, row], Ci[..., col, :][..., :, col]  # a[s, t] = Ci[I_s, I_t], b: J's
    c, d = Ci[..., row, :][..., :, col], Ci[..., col, :][..., :, row]
    D = lam * Ci[..., row, col][..., :, None] * Ci[..., row, col][..., None, :] + (mu - lam * lnJ)[..., None, None] * (
        a * b + c * d
    )
    return S, D, 0.5 * mu * (np.trace(C, axis1=-2, axis2=-1) - 3) - mu * lnJ + 0.5 * lam * lnJ**2


def element(
    grad: np.ndarray, dx: np.ndarray, ue: np.ndarray, lam: float, mu: float, law: str = "svk", tangent: bool = True
):
    """Total-Lagrangian element internal forces and tangents of a hyperelastic solid.

    Args:
        grad: (e, q, 27, 3) dN/dX, 1/mm.  dx: (e, q) weights, mm^3.
        ue: (e, 27, 3) nodal displacements, mm.  lam, mu: Lame parameters, MPa.  law: `material`.
    Returns:
        fe (e, 81) internal forces, N; Ke (e, 81, 81) tangents, N/mm (None unless tangent);
        strain energy, N mm.
    """
    eye = np.eye(3)
    F = eye + np.einsum("eai,eqaj->eqij", ue, grad)
    S, D, psi = material(F, lam, mu, law)
    energy = float(np.sum(psi * dx))
    fe = np.einsum("eqil,eqal->eai", (F @ S) * dx[..., None, None], grad).reshape(ue.shape[0], -1)
    if not tangent:
        return fe, None, energy
    # B[s, (a, i)]: the variation of Green strain s (Voigt) with u_ai, from D_aiJL = F_iJ dN_a/dX_L
    Dg = np.einsum("eqiJ,eqaL->eqaiJL", F, grad)
    B = np.stack([Dg[..., i, j] + (Dg[..., j, i] if i != j else 0) for i, j in _PAIRS], axis=2)
    ne, nq = grad.shape[:2]
    B = B.reshape(ne, nq, 6, -1)  # (e, q, 6, 81)
    nd = B.shape[-1]
    DB = np.matmul(D, B) * dx[:, :, None, None]
    Bt = np.ascontiguousarray(B.reshape(ne, nq * 6, nd).transpose(0, 2, 1))  # contiguous: BLAS matmul
    Ke = np.matmul(Bt, DB.reshape(ne, nq * 6, nd))
    # initial-stress part, the same for each component i: sum_q dN_a . S . dN_b dx
    Ga = np.ascontiguousarray(grad.transpose(0, 2, 1, 3)).reshape(ne, 27, -1)  # (e, 27, q 3)
    SG = np.ascontiguousarray(np.matmul(grad, S * dx[..., None, None]).transpose(0, 2, 1, 3)).reshape(ne, 27, -1)
    kg = np.matmul(SG, Ga.transpose(0, 2, 1))
    Ke += np.einsum("eab,ik->eaibk", kg, eye).reshape(ne, nd, nd)
    return fe, Ke, energy


def assemble(m: StripMesh, u: np.ndarray, lam: float, mu: float, law: str = "svk", tangent: bool = True):
    """Global internal force (3n,) N, tangent (3n, 3n) CSR N/mm (or None) and strain energy N mm."""
    n = u.size
    f = np.zeros(n)
    rows, vals, energy = [], [], 0.0
    for s in range(0, m.edofs.shape[0], _CHUNK):
        ed = m.edofs[s : s + _CHUNK]
        fe, Ke, w = element(
            m.grad[s : s + _CHUNK], m.dx[s : s + _CHUNK], u[ed].reshape(ed.shape[0], -1, 3), lam, mu, law, tangent
        )
        np.add.at(f, ed.ravel(), fe.ravel())
        energy += w
        if tangent:
            rows.append(ed)
            vals.append(Ke)
    if not tangent:
        return f, None, energy
    ed = np.concatenate(rows)
    Kv = np.concatenate(vals)
    i = np.broadcast_to(ed[:, :, None], Kv.shape).ravel()
    j = np.broadcast_to(ed[:, None, :], Kv.shape).ravel()
    K = sp.csr_matrix((Kv.ravel(), (i, j)), shape=(n, n))
    return f, K, energy

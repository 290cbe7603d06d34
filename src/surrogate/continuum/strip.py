"""A plate strip bent into a circle, as a 3D nonlinear solid: the reference for the wide-strip law.

Total-Lagrangian hyperelastic solid (St Venant-Kirchhoff by default, compressible neo-Hookean as a
check) on triquadratic hexahedra (skfem ElementHex2, 27 nodes, 3x3x3 Gauss points). The strip runs
along x (length L), its depth b along y, its thickness t along z;
a quarter is modelled, 0 <= x <= L/2 and 0 <= y <= b/2, with symmetry planes at mid-length (u_x = 0)
and mid-depth (u_y = 0). The end face x = L/2 is turned by theta about the y axis, so the strip
curls towards +z with nominal curvature kappa = theta / (L/2). Two end conditions:

- "plane": the end face stays on a plane of normal n(theta) whose offset along n is free (zero net
  axial force) and slides freely on it (curls, changes thickness, contracts in y). Every section of
  the uniformly bent infinite strip is a plane of symmetry, so this reproduces that state exactly:
  there is no end zone, and the strip length only sets how many elements span the arc.
- "rigid": the end face is turned and moved rigidly (free only to contract in y), so it cannot
  curl anticlastically; the middle recovers the uniform state only if the strip is long enough.

The moment is read from the end reactions (net force checked to vanish), the curvature from the
rotation of the cross sections in the middle, kappa = d(theta)/dX (X the undeformed length), as the
beam frame's curvature (the rotation rate of its sections) is. Validation only: nothing else
imports this module; `benchmarks/strip.py` prints the comparison with `surrogate.fe.strip`.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee
from scipy.sparse.linalg import splu
from skfem import Basis, ElementHex2, MeshHex

__all__ = [
    "StripMesh",
    "strip_mesh",
    "material",
    "element",
    "assemble",
    "bent_map",
    "StripState",
    "StripResult",
    "bend_strip",
]

log = logging.getLogger(__name__)

_CHUNK = 128  # elements per vectorised kernel call: bounds the (chunk, 27, 6, 81) B-matrix memory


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


def bent_map(X: np.ndarray, kappa: float) -> np.ndarray:
    """(n, 3) positions, mm, of reference points X (n, 3) bent to a circle of curvature kappa (1/mm).

    Sections X = const turn by kappa X about the line x = 0, z = 1/kappa; fibres keep their
    distance from it (the inextensible-plane-section state, anticlastic effects left out).
    """
    x = X.copy()
    if kappa == 0.0:
        return x
    r = 1.0 / kappa - X[:, 2]
    x[:, 0] = r * np.sin(kappa * X[:, 0])
    x[:, 2] = 1.0 / kappa - r * np.cos(kappa * X[:, 0])
    return x


def _rotate_xz(v: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(n, 3) vectors v turned by angle (n,) rad about y, in the sense that takes e_x towards e_z."""
    c, s = np.cos(angle), np.sin(angle)
    out = v.copy()
    out[:, 0] = c * v[:, 0] - s * v[:, 2]
    out[:, 2] = s * v[:, 0] + c * v[:, 2]
    return out


class _Constraints:
    """u = T q + g: the symmetry planes and the end face on its plane n(theta) . x = d, d free.

    q holds the free components of the other nodes, then the end face's motion along
    m = e_y x n (in its plane): each end node's own slide ("plane") or one slide of the whole,
    undeformed face ("rigid": x . m = Z + c, c free), then the offset d. The body could still slide
    along z as a whole, so one node of the mid-length section keeps u_z = 0; its reaction is zero
    by the mid-length symmetry (checked).
    """

    def __init__(self, m: StripMesh, end: str):
        if end not in ("plane", "rigid"):
            raise ValueError(f"end = {end!r}: must be 'plane' or 'rigid'")
        X = m.X
        tol = 1e-9 * m.half_length
        self.n3 = 3 * X.shape[0]
        self.mid = np.flatnonzero(np.abs(X[:, 0]) < tol)
        self.end_nodes = np.flatnonzero(np.abs(X[:, 0] - m.half_length) < tol)
        fixed = np.zeros(self.n3, bool)
        fixed[3 * self.mid] = True
        fixed[3 * np.flatnonzero(np.abs(X[:, 1]) < tol) + 1] = True
        cand = self.mid[np.abs(X[self.mid, 1]) < tol]
        self.pin = int(cand[np.argmin(np.abs(X[cand, 2]))])
        fixed[3 * self.pin + 2] = True
        fixed[3 * self.end_nodes] = True  # x and z of the end nodes: the slides and d
        fixed[3 * self.end_nodes + 2] = True
        self.free = np.flatnonzero(~fixed)
        self.end = end
        self.X = X

    @staticmethod
    def frame(theta: float) -> tuple[np.ndarray, np.ndarray]:
        """End-face normal n and in-face direction m (3,) at end rotation theta."""
        c, s = math.cos(theta), math.sin(theta)
        return np.array([c, 0.0, s]), np.array([-s, 0.0, c])

    def build(self, theta: float) -> tuple[sp.csr_matrix, np.ndarray]:
        """T (3n, nq) and g (3n,) mm at end rotation theta."""
        n, mv = self.frame(theta)
        Xe = self.X[self.end_nodes]
        ne, nf = self.end_nodes.size, self.free.size
        slides = ne if self.end == "plane" else 1
        rows, cols, vals = [self.free], [np.arange(nf)], [np.ones(nf)]
        for k in (0, 2):
            rows += [3 * self.end_nodes + k, 3 * self.end_nodes + k]
            cols += [nf + np.arange(ne) % slides, np.full(ne, nf + slides)]
            vals += [np.full(ne, mv[k]), np.full(ne, n[k])]
        T = sp.csr_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(self.n3, nf + slides + 1)
        )
        g = np.zeros((self.X.shape[0], 3))
        ge = -(Xe @ n)[:, None] * n  # so that x . n = d
        if self.end == "rigid":
            ge += (Xe[:, 2] - Xe @ mv)[:, None] * mv  # so that x . m = Z + c
        g[self.end_nodes] = ge
        return T, g.ravel()

    def project(self, u: np.ndarray, theta: float) -> np.ndarray:
        """q of the constrained field nearest to u (mm) at end rotation theta."""
        n, mv = self.frame(theta)
        xe = self.X[self.end_nodes] + u.reshape(-1, 3)[self.end_nodes]
        slide = xe @ mv - (self.X[self.end_nodes] @ mv if self.end == "plane" else 0.0)
        if self.end == "rigid":
            slide = [np.mean(slide - self.X[self.end_nodes, 2])]
        return np.concatenate([u[self.free], slide, [np.mean(xe @ n)]])


@dataclass(frozen=True)
class StripState:
    """One converged load step of the bent quarter strip.

    Attributes:
        theta: end rotation, rad; kappa_nominal = theta / (L/2), 1/mm.
        kappa: rotation rate of the sections in the middle, d(theta)/dX, 1/mm (least squares).
        kappa_centre: curvature of the deformed centre line (y = 0, z = 0) there, 1/mm (circle fit).
        moment: bending moment of the full section from the end reactions, N mm.
        moment_mid: the same from the mid-length symmetry reactions, N mm (equilibrium check).
        force: (2,) net end reaction of the quarter along x and z, N (should vanish; pure bending).
        force_mid: net x reaction at mid-length and z reaction of the pinned node, N (should vanish).
        ratio: moment / (E I kappa), E I = E b t^3 / 12 of the undeformed section.
        newton: Newton iterations.
        energy: strain energy of the full strip, N mm.
        u: (3n,) displacements of the quarter, mm.
    """

    theta: float
    kappa_nominal: float
    kappa: float
    kappa_centre: float
    moment: float
    moment_mid: float
    force: np.ndarray
    force_mid: np.ndarray
    ratio: float
    newton: int
    energy: float
    u: np.ndarray


@dataclass(frozen=True)
class StripResult:
    """The load path of one strip.

    Attributes:
        states: one StripState per requested curvature, in order.
        dofs: unknowns after the constraints.
        elements: hexahedra in the quarter.
        mesh: the mesh (for post-processing).
    """

    states: tuple[StripState, ...]
    dofs: int
    elements: int
    mesh: StripMesh


def _circle_curvature(p: np.ndarray) -> float:
    """1/radius, 1/mm, of the least-squares circle (algebraic fit) through points p (k, 2), mm."""
    A = np.column_stack([2 * p, np.ones(len(p))])
    c = np.linalg.lstsq(A, (p**2).sum(1), rcond=None)[0]
    return 1.0 / math.sqrt(c[2] + c[0] ** 2 + c[1] ** 2)


def _measure(m: StripMesh, con: _Constraints, u: np.ndarray, f: np.ndarray, middle: float):
    """kappa, kappa_centre, moment, moment_mid, force, force_mid of a converged field."""
    X = m.X
    x = X + u.reshape(-1, 3)
    F = f.reshape(-1, 3)
    tol = 1e-9 * m.half_length
    planes = np.unique(np.round(X[:, 0], 9))
    planes = planes[planes <= middle * m.half_length + tol]
    angles = []
    for Xk in planes:
        sec = np.abs(X[:, 0] - Xk) < tol
        pts = x[sec][:, [0, 2]]
        d = np.linalg.svd(pts - pts.mean(0), full_matrices=False)[2][0]  # the section's trace in xz
        up = pts[X[sec, 2] > 0].mean(0) - pts[X[sec, 2] < 0].mean(0)  # bottom to top face: the sense of m
        d = d if d @ up > 0 else -d  # d = m = (-sin theta, cos theta)
        angles.append(math.atan2(-d[0], d[1]))
    kappa = float(np.polyfit(planes, np.unwrap(angles), 1)[0])
    zc = np.unique(X[:, 2])[np.argmin(np.abs(np.unique(X[:, 2])))]
    line = (np.abs(X[:, 1]) < tol) & (np.abs(X[:, 2] - zc) < tol) & (X[:, 0] <= middle * m.half_length + tol)
    kappa_centre = _circle_curvature(x[line][:, [0, 2]])
    # moments about y through the end plane's centre; the bending sense (towards +z) makes -M_y > 0
    e = con.end_nodes
    r = x[e] - x[e].mean(0)
    moment = -2.0 * float(np.sum(r[:, 2] * F[e, 0] - r[:, 0] * F[e, 2]))
    mid = con.mid
    rm = x[mid] - x[mid].mean(0)
    moment_mid = 2.0 * float(np.sum(rm[:, 2] * F[mid, 0]))
    force = F[e][:, [0, 2]].sum(0)  # y: the mid-depth symmetry reactions of the y = 0 row, not a load
    force_mid = np.array([F[mid, 0].sum(), F[con.pin, 2]])
    return kappa, kappa_centre, moment, moment_mid, force, force_mid


def bend_strip(
    depth: float,
    thickness: float,
    radii: list[float] | np.ndarray,
    E: float = 26.0,
    nu: float = 0.48,
    *,
    half_length: float = 40.0,
    nx: int = 20,
    ny: int = 10,
    nz: int = 2,
    edge_ratio: float = 4.0,
    end: str = "plane",
    law: str = "svk",
    middle: float = 0.5,
    max_growth: float = 2.0,
    tol: float = 1e-9,
    max_iter: int = 25,
) -> StripResult:
    """Bend the strip through the radii (decreasing) by turning its end, Newton at each step.

    Args:
        depth, thickness: b, t, mm.  radii: (k,) bending radii R = 1/kappa_nominal, mm, > 0.
        E, nu: Young's modulus (MPa) and Poisson ratio (the Lame parameters of either law).
        half_length: L/2, mm.  nx, ny, nz, edge_ratio: the mesh (strip_mesh).
        end: "plane" or "rigid" (module docstring).
        law: "svk" or "neo-hookean" (`material`).
        middle: the sections read for the curvature are those with X <= middle L/2 (the middle of
            the full strip is X = 0).
        max_growth: a load step at most multiplies the end rotation by this (the first goes
            straight to the first radius); a step whose Newton fails is halved.
        tol: Newton stops when the reduced residual is below tol times the end-reaction norm.
    Returns:
        StripResult with one state per radius.
    """
    radii = np.asarray(radii, dtype=float)
    if not (np.all(radii > 0) and np.all(np.diff(radii) < 0)):
        raise ValueError(f"radii = {radii}: must be > 0 and decreasing (the load path bends harder)")
    if law not in LAWS:
        raise ValueError(f"law = {law!r}: must be one of {LAWS}")
    m = strip_mesh(depth, thickness, half_length, nx, ny, nz, edge_ratio)
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))
    EI = E * depth * thickness**3 / 12
    con = _Constraints(m, end)
    u = np.zeros(con.n3)
    theta_old, states, history = 0.0, [], []
    for R in radii:
        theta_goal = half_length / R
        while theta_old < theta_goal - 1e-14:
            theta = min(theta_goal, theta_old * max_growth) if theta_old > 0 else theta_goal
            while True:
                ok, u_new, it, f = _newton(
                    m, con, _predict(m.X, history, theta / half_length), theta, lam, mu, law, tol, max_iter
                )
                if ok:
                    break
                theta = 0.5 * (theta_old + theta)
                log.info("Newton failed; end rotation step halved to %.4f rad", theta - theta_old)
                if theta - theta_old < 1e-4:
                    raise RuntimeError(f"Newton does not converge near theta = {theta_old:.4f} rad")
            u, theta_old = u_new, theta
            history = (history + [(theta / half_length, _local_deviation(m.X, u, theta / half_length))])[-2:]
            log.info("theta = %.4f rad, R = %.2f mm: %d Newton iterations", theta, half_length / theta, it)
        _, _, energy = assemble(m, u, lam, mu, law, tangent=False)
        kap, kc, M, Mm, Fe, Fm = _measure(m, con, u, f, middle)
        states.append(
            StripState(
                theta_old, theta_old / half_length, kap, kc, M, Mm, Fe, Fm, M / (EI * kap), it, 4 * energy, u.copy()
            )
        )
    dofs = con.build(theta_old)[0].shape[1]
    return StripResult(tuple(states), dofs, m.edofs.shape[0], m)


def _local_deviation(X: np.ndarray, u: np.ndarray, kappa: float) -> np.ndarray:
    """(n, 3) the field u (3n,) less the bent_map at kappa, in the frame of each node's section, mm."""
    return _rotate_xz(u.reshape(-1, 3) - (bent_map(X, kappa) - X), -kappa * X[:, 0])


def _predict(X: np.ndarray, history: list[tuple[float, np.ndarray]], kappa: float) -> np.ndarray:
    """(3n,) starting field at nominal curvature kappa, mm.

    The bent_map plus the deviation from it (anticlastic curl, Poisson changes) carried in the
    sections' own frames, extrapolated linearly in kappa from the last two converged states
    (it grows like kappa for a narrow strip and saturates for a wide one).
    """
    dev = np.zeros_like(X)
    if len(history) == 1:
        k0, d0 = history[-1]
        dev = d0 * (kappa / k0)
    elif len(history) > 1:
        (ka, da), (k0, d0) = history[-2:]
        dev = d0 + (kappa - k0) / (k0 - ka) * (d0 - da)
    return (bent_map(X, kappa) - X + _rotate_xz(dev, kappa * X[:, 0])).ravel()


def _solve(A: sp.spmatrix, b: np.ndarray) -> np.ndarray:
    """A x = b for the sparse symmetric tangent, LU after a reverse Cuthill-McKee ordering.

    The quarter strip is a long thin band of dofs: RCM keeps the factor's profile to that band
    (here some 10x less fill, and time, than SuperLU's own minimum-degree orderings).
    """
    A = A.tocsr()
    p = reverse_cuthill_mckee(A, symmetric_mode=True)
    x = np.empty_like(b)
    x[p] = splu(A[p][:, p].tocsc(), permc_spec="NATURAL").solve(b[p])
    return x


def _newton(
    m: StripMesh,
    con: _Constraints,
    u: np.ndarray,
    theta: float,
    lam: float,
    mu: float,
    law: str,
    tol: float,
    max_iter: int,
):
    """Newton at end rotation theta from the predicted field u (3n,) mm, projected onto the constraints.

    Returns (converged, u, iterations, internal forces f (3n,) N).
    """
    T, g = con.build(theta)
    u = T @ con.project(u, theta) + g
    scale = r0 = None
    for it in range(max_iter + 1):
        f, K, _ = assemble(m, u, lam, mu, law)
        r = T.T @ f
        rn = float(np.linalg.norm(r))
        react = np.linalg.norm(f[3 * con.end_nodes[:, None] + np.arange(3)])
        scale = react if scale is None else max(scale, react)
        r0 = rn if r0 is None else r0
        log.debug("  iteration %d: |r| = %.3e N (end reactions %.3e N)", it, rn, scale)
        if rn <= tol * scale and it > 0:
            return True, u, it, f
        if it == max_iter or rn > 1e3 * r0 or (it >= 10 and rn > r0):  # diverging: a smaller step will do
            break
        dq = _solve(T.T @ K @ T, -r)
        if not np.all(np.isfinite(dq)):
            break
        u = u + T @ dq
    return False, u, max_iter, f

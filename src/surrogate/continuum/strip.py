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
The mesh, the laws and kernel, the bent map and the constraints live in `_strip_mesh`, `_strip_solid`,
`_strip_kinematics` and `_strip_constraints`; this module holds the bending solve.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee
from scipy.sparse.linalg import splu

from ._strip_constraints import _Constraints
from ._strip_kinematics import _rotate_xz, bent_map
from ._strip_mesh import StripMesh, strip_mesh
from ._strip_mesh import graded as graded  # importable from here as before
from ._strip_solid import LAWS, assemble, element, material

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

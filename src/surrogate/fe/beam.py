"""The 2D co-rotational beam element, vectorised over all elements.

Rigid-body motion is filtered out by a frame that follows the chord; in that frame the element is
linear (axial N, end moments M1, M2), which makes it exact for large rotations as the mesh refines
(Crisfield 1991, ch. 7; Battini 2002). Element dofs: [u1, w1, theta1, u2, w2, theta2] in mm, rad.

Three refinements, each off in a classic frame: rigid end zones (the flexible part runs between
points offset along the axis from the nodes, which carry them rigidly as they rotate; rigid in
bending only, since along the axis a joint stretches with the member through it); Timoshenko
shear (the interdependent-interpolation element, exact in linear theory for any length); and the
wide-strip moment-curvature law of `strip`, on the element's mean curvature.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .strip import strip_coefficient, strip_law

__all__ = ["Sections", "ElementState", "element_state"]

SHEAR_FACTOR = 5.0 / 6.0  # a rectangular section's (Timoshenko, Cowper's value for nu -> 0)


@dataclass(frozen=True)
class Sections:
    """Per-element section and reference data.

    Attributes:
        EA: (m,) axial stiffness, N.
        EI: (m,) bending stiffness, N*mm^2.
        area: (m,) section area, mm^2.
        c_over_I: (m,) outer-fibre distance over second moment, 1/mm^3.
        L0: (m,) undeformed node-to-node lengths, mm.
        cos0, sin0: (m,) undeformed chord direction.
        offsets: (m, 2) rigid end zones at the first and second node, mm.
        phi: (m,) shear flexibility 12 EI / (k G A L^2) of the flexible length (0: Euler-Bernoulli).
        strip: (m,) wide-strip coefficient c, mu^2 = c |kappa| (0: linear moment-curvature).
        nu: Poisson ratio of the strip law.
    """

    EA: np.ndarray
    EI: np.ndarray
    area: np.ndarray
    c_over_I: np.ndarray
    L0: np.ndarray
    cos0: np.ndarray
    sin0: np.ndarray
    offsets: np.ndarray
    phi: np.ndarray
    strip: np.ndarray
    nu: float

    @classmethod
    def of(
        cls,
        nodes: np.ndarray,
        elements: np.ndarray,
        thickness: np.ndarray,
        depth: float,
        E: float,
        nu: float,
        *,
        offsets: np.ndarray | None = None,
        shear: bool = False,
        strip: bool = False,
    ) -> Sections:
        """Rectangular sections b x t of modulus E (MPa) and Poisson ratio nu on the frame's elements."""
        d = nodes[elements[:, 1]] - nodes[elements[:, 0]]
        L0 = np.hypot(d[:, 0], d[:, 1])
        area = depth * thickness
        inertia = depth * thickness**3 / 12.0
        offsets = np.zeros((len(elements), 2)) if offsets is None else np.asarray(offsets, dtype=float)
        flexible = L0 - offsets.sum(axis=1)
        G = E / (2.0 * (1.0 + nu))
        phi = 12.0 * E * inertia / (SHEAR_FACTOR * G * area * flexible**2) if shear else np.zeros(len(elements))
        return cls(
            EA=E * area,
            EI=E * inertia,
            area=area,
            c_over_I=(thickness / 2.0) / inertia,
            L0=L0,
            cos0=d[:, 0] / L0,
            sin0=d[:, 1] / L0,
            offsets=offsets,
            phi=phi,
            strip=strip_coefficient(depth, thickness, nu) if strip else np.zeros(len(elements)),
            nu=float(nu),
        )


@dataclass(frozen=True)
class ElementState:
    """Element forces at one displacement state.

    Attributes:
        force: (m, 6) global internal force vectors, N and N*mm.
        stiffness: (m, 6, 6) global tangent stiffness matrices.
        N: (m,) axial force, N (tension positive).
        M1, M2: (m,) end moments in the co-rotated frame, N*mm.
    """

    force: np.ndarray
    stiffness: np.ndarray
    N: np.ndarray
    M1: np.ndarray
    M2: np.ndarray


def element_state(nodes: np.ndarray, elements: np.ndarray, sec: Sections, u: np.ndarray) -> ElementState:
    """Internal forces and tangent stiffness of every element.

    Args:
        nodes: (n, 2) undeformed coordinates, mm.
        elements: (m, 2) node ids.
        sec: section data from Sections.of.
        u: (n, 3) nodal displacements [ux mm, uy mm, rotation rad].
    Returns:
        ElementState with global (m, 6) forces and (m, 6, 6) tangents.
    """
    force, stiffness, N, M1, M2 = _corotational(
        nodes, elements, sec.EA, sec.EI, sec.L0, sec.cos0, sec.sin0, sec.offsets, sec.phi, sec.strip, sec.nu, u
    )
    return ElementState(force=force, stiffness=stiffness, N=N, M1=M1, M2=M2)


@njit(cache=True)
def _corotational(
    nodes: np.ndarray,
    elements: np.ndarray,
    EA: np.ndarray,
    EI: np.ndarray,
    L0: np.ndarray,
    cos0: np.ndarray,
    sin0: np.ndarray,
    offsets: np.ndarray,
    phi: np.ndarray,
    strip: np.ndarray,
    nu: float,
    u: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    m = elements.shape[0]
    force = np.empty((m, 6))
    stiffness = np.empty((m, 6, 6))
    N, M1, M2 = np.empty(m), np.empty(m), np.empty(m)
    W = np.zeros((4, 6))
    D = np.zeros((4, 4))
    DW = np.empty((4, 6))
    fs = np.empty(6)
    Ks = np.empty((6, 6))
    for e in range(m):
        i, j = elements[e, 0], elements[e, 1]
        # The flexible part runs between p_i = x_i + R(theta_i) o_i and p_j = x_j + R(theta_j) o_j,
        # with o_i, o_j the rigid end zones along the undeformed axis (zero in a classic frame).
        ci, si = math.cos(u[i, 2]), math.sin(u[i, 2])
        cj, sj = math.cos(u[j, 2]), math.sin(u[j, 2])
        oi, oj = offsets[e, 0], -offsets[e, 1]
        rix, riy = oi * (ci * cos0[e] - si * sin0[e]), oi * (si * cos0[e] + ci * sin0[e])
        rjx, rjy = oj * (cj * cos0[e] - sj * sin0[e]), oj * (sj * cos0[e] + cj * sin0[e])
        dx = nodes[j, 0] - nodes[i, 0] + u[j, 0] - u[i, 0] + rjx - rix
        dy = nodes[j, 1] - nodes[i, 1] + u[j, 1] - u[i, 1] + rjy - riy
        Lf = L0[e] - offsets[e, 0] - offsets[e, 1]
        Ln = math.hypot(dx, dy)
        c, s = dx / Ln, dy / Ln
        # Rigid rotation of the chord, relative to its start so that it stays in (-pi, pi].
        alpha = math.atan2(cos0[e] * s - sin0[e] * c, cos0[e] * c + sin0[e] * s)
        t1 = _wrap(u[i, 2] - alpha)
        t2 = _wrap(u[j, 2] - alpha)
        stretch = (Ln * Ln - Lf * Lf) / (Ln + Lf)  # Ln - Lf without cancellation
        # A joint is rigid against bending (the other member's material is there too), but along
        # the member's axis the stress flows through the joint in the member's own section, so
        # the joint stretches with it: the axial compliance is that of the whole length L0.
        N[e] = EA[e] * stretch / L0[e]
        # Bending: the strain energy is Lf Phi(kappa) + 6 EI / (Lf (1 + phi)) theta_a^2 in the
        # mean curvature kappa = (t2 - t1) / Lf (where the strip law acts) and the antisymmetric
        # rotation theta_a = (t1 + t2) / 2 (which carries the shear); both linear when off.
        kappa = (t2 - t1) / Lf
        f, f_t = strip_law(kappa, strip[e], nu)
        m_kappa = EI[e] * kappa * f
        c_anti = 6.0 * EI[e] / (Lf * (1.0 + phi[e]))
        theta_a = 0.5 * (t1 + t2)
        M1[e] = -m_kappa + c_anti * theta_a
        M2[e] = m_kappa + c_anti * theta_a
        k_sym = EI[e] * f_t / Lf
        # Rows of W: r = d(Ln)/d(dofs), b1 and b2 = d(local end rotations)/d(dofs), z = Ln d(beta)/d(dofs).
        W[0, 0], W[0, 1], W[0, 3], W[0, 4] = -c, -s, c, s
        W[3, 0], W[3, 1], W[3, 3], W[3, 4] = s, -c, -s, c
        for a in range(6):
            W[1, a] = -W[3, a] / Ln
            W[2, a] = -W[3, a] / Ln
        W[1, 2] = 1.0
        W[2, 5] = 1.0
        for a in range(6):
            fs[a] = N[e] * W[0, a] + M1[e] * W[1, a] + M2[e] * W[2, a]
        # K = B^T D B (material) + N/Ln z z^T + (M1 + M2)/Ln^2 (r z^T + z r^T) (geometric) = W^T D W.
        D[0, 0] = EA[e] / L0[e]
        D[1, 1] = D[2, 2] = k_sym + 0.5 * c_anti
        D[1, 2] = D[2, 1] = -k_sym + 0.5 * c_anti
        D[0, 3] = D[3, 0] = (M1[e] + M2[e]) / (Ln * Ln)
        D[3, 3] = N[e] / Ln
        for p in range(4):
            for b in range(6):
                acc = 0.0
                for q in range(4):
                    acc += D[p, q] * W[q, b]
                DW[p, b] = acc
        for a in range(6):
            for b in range(a, 6):
                acc = 0.0
                for p in range(4):
                    acc += W[p, a] * DW[p, b]
                Ks[a, b] = acc
                Ks[b, a] = acc
        # Back to the nodes: d(p_i)/d(theta_i) = (-r_iy, r_ix), so f = T^T fs and
        # K = T^T Ks T, plus fs . d2(p)/d(theta)^2 = -fs . r on each rotation's diagonal.
        _offset_transform(fs, Ks, rix, riy, rjx, rjy, force[e], stiffness[e])
    return force, stiffness, N, M1, M2


@njit(cache=True)
def _offset_transform(
    fs: np.ndarray, Ks: np.ndarray, rix: float, riy: float, rjx: float, rjy: float, f: np.ndarray, K: np.ndarray
) -> None:
    """Node forces f (6,) and tangent K (6, 6) from those of the flexible part, in place.

    T is the identity but for T[0, 2], T[1, 2] = -r_iy, r_ix and T[3, 5], T[4, 5] = -r_jy, r_jx, so
    T^T Ks T only adds multiples of columns (then rows) 0, 1 to 2 and 3, 4 to 5.
    """
    for a in range(6):
        f[a] = fs[a]
        for b in range(6):
            K[a, b] = Ks[a, b]
    f[2] += -riy * fs[0] + rix * fs[1]
    f[5] += -rjy * fs[3] + rjx * fs[4]
    for r in range(6):
        K[r, 2] += -riy * K[r, 0] + rix * K[r, 1]
        K[r, 5] += -rjy * K[r, 3] + rjx * K[r, 4]
    for c in range(6):
        K[2, c] += -riy * K[0, c] + rix * K[1, c]
        K[5, c] += -rjy * K[3, c] + rjx * K[4, c]
    K[2, 2] -= fs[0] * rix + fs[1] * riy
    K[5, 5] -= fs[3] * rjx + fs[4] * rjy


def element_stress(state: ElementState, sec: Sections) -> np.ndarray:
    """(m,) peak fibre stress |N|/A + |M| c / I over both element ends, MPa."""
    moment = np.maximum(np.abs(state.M1), np.abs(state.M2))
    return np.abs(state.N) / sec.area + moment * sec.c_over_I


@njit(cache=True)
def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi

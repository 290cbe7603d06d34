"""The 2D co-rotational Euler-Bernoulli beam element, vectorised over all elements.

Rigid-body motion is filtered out by a frame that follows the chord; in that frame the element is
linear (axial N, end moments M1, M2), which makes it exact for large rotations as the mesh refines
(Crisfield 1991, ch. 7; Battini 2002). Element dofs: [u1, w1, theta1, u2, w2, theta2] in mm, rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["Sections", "ElementState", "element_state"]


@dataclass(frozen=True)
class Sections:
    """Per-element section and reference data.

    Attributes:
        EA: (m,) axial stiffness, N.
        EI: (m,) bending stiffness, N*mm^2.
        area: (m,) section area, mm^2.
        c_over_I: (m,) outer-fibre distance over second moment, 1/mm^3.
        L0: (m,) undeformed lengths, mm.
        cos0, sin0: (m,) undeformed chord direction.
    """

    EA: np.ndarray
    EI: np.ndarray
    area: np.ndarray
    c_over_I: np.ndarray
    L0: np.ndarray
    cos0: np.ndarray
    sin0: np.ndarray

    @classmethod
    def of(cls, nodes: np.ndarray, elements: np.ndarray, thickness: np.ndarray, depth: float, E: float) -> "Sections":
        """Rectangular sections b x t of modulus E (MPa) on the frame's elements."""
        d = nodes[elements[:, 1]] - nodes[elements[:, 0]]
        L0 = np.hypot(d[:, 0], d[:, 1])
        area = depth * thickness
        inertia = depth * thickness**3 / 12.0
        return cls(
            EA=E * area,
            EI=E * inertia,
            area=area,
            c_over_I=(thickness / 2.0) / inertia,
            L0=L0,
            cos0=d[:, 0] / L0,
            sin0=d[:, 1] / L0,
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
    force, stiffness, N, M1, M2 = _corotational(nodes, elements, sec.EA, sec.EI, sec.L0, sec.cos0, sec.sin0, u)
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
    u: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    m = elements.shape[0]
    force = np.empty((m, 6))
    stiffness = np.empty((m, 6, 6))
    N, M1, M2 = np.empty(m), np.empty(m), np.empty(m)
    W = np.zeros((4, 6))
    D = np.zeros((4, 4))
    for e in range(m):
        i, j = elements[e, 0], elements[e, 1]
        dx = nodes[j, 0] - nodes[i, 0] + u[j, 0] - u[i, 0]
        dy = nodes[j, 1] - nodes[i, 1] + u[j, 1] - u[i, 1]
        Ln = math.hypot(dx, dy)
        c, s = dx / Ln, dy / Ln
        # Rigid rotation of the chord, relative to its start so that it stays in (-pi, pi].
        alpha = math.atan2(cos0[e] * s - sin0[e] * c, cos0[e] * c + sin0[e] * s)
        t1 = _wrap(u[i, 2] - alpha)
        t2 = _wrap(u[j, 2] - alpha)
        stretch = (Ln * Ln - L0[e] * L0[e]) / (Ln + L0[e])  # Ln - L0 without cancellation
        k = EI[e] / L0[e]
        N[e] = EA[e] * stretch / L0[e]
        M1[e] = k * (4.0 * t1 + 2.0 * t2)
        M2[e] = k * (2.0 * t1 + 4.0 * t2)
        # Rows of W: r = d(Ln)/d(dofs), b1 and b2 = d(local end rotations)/d(dofs), z = Ln d(beta)/d(dofs).
        W[0, 0], W[0, 1], W[0, 3], W[0, 4] = -c, -s, c, s
        W[3, 0], W[3, 1], W[3, 3], W[3, 4] = s, -c, -s, c
        for a in range(6):
            W[1, a] = -W[3, a] / Ln
            W[2, a] = -W[3, a] / Ln
        W[1, 2] = 1.0
        W[2, 5] = 1.0
        for a in range(6):
            force[e, a] = N[e] * W[0, a] + M1[e] * W[1, a] + M2[e] * W[2, a]
        # K = B^T D B (material) + N/Ln z z^T + (M1 + M2)/Ln^2 (r z^T + z r^T) (geometric) = W^T D W.
        D[0, 0] = EA[e] / L0[e]
        D[1, 1] = D[2, 2] = 4.0 * k
        D[1, 2] = D[2, 1] = 2.0 * k
        D[0, 3] = D[3, 0] = (M1[e] + M2[e]) / (Ln * Ln)
        D[3, 3] = N[e] / Ln
        for a in range(6):
            for b in range(a, 6):
                acc = 0.0
                for p in range(4):
                    for q in range(4):
                        acc += W[p, a] * D[p, q] * W[q, b]
                stiffness[e, a, b] = acc
                stiffness[e, b, a] = acc
    return force, stiffness, N, M1, M2


def element_stress(state: ElementState, sec: Sections) -> np.ndarray:
    """(m,) peak fibre stress |N|/A + |M| c / I over both element ends, MPa."""
    moment = np.maximum(np.abs(state.M1), np.abs(state.M2))
    return np.abs(state.N) / sec.area + moment * sec.c_over_I


@njit(cache=True)
def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi

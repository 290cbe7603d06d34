"""The 2D co-rotational Euler-Bernoulli beam element, vectorised over all elements.

Rigid-body motion is filtered out by a frame that follows the chord; in that frame the element is
linear (axial N, end moments M1, M2), which makes it exact for large rotations as the mesh refines
(Crisfield 1991, ch. 7; Battini 2002). Element dofs: [u1, w1, theta1, u2, w2, theta2] in mm, rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
    i, j = elements[:, 0], elements[:, 1]
    dx = nodes[j, 0] - nodes[i, 0] + u[j, 0] - u[i, 0]
    dy = nodes[j, 1] - nodes[i, 1] + u[j, 1] - u[i, 1]
    Ln = np.hypot(dx, dy)
    c, s = dx / Ln, dy / Ln
    # Rigid rotation of the chord, taken relative to its start so that it stays in (-pi, pi].
    alpha = np.arctan2(sec.cos0 * s - sec.sin0 * c, sec.cos0 * c + sec.sin0 * s)
    t1 = _wrap(u[i, 2] - alpha)
    t2 = _wrap(u[j, 2] - alpha)
    stretch = (Ln * Ln - sec.L0 * sec.L0) / (Ln + sec.L0)  # Ln - L0 without cancellation
    k = sec.EI / sec.L0
    N = sec.EA * stretch / sec.L0
    M1 = k * (4.0 * t1 + 2.0 * t2)
    M2 = k * (2.0 * t1 + 4.0 * t2)

    m = len(elements)
    zero = np.zeros(m)
    r = np.column_stack([-c, -s, zero, c, s, zero])  # d(Ln)/d(dofs)
    z = np.column_stack([s, -c, zero, -s, c, zero])  # Ln * d(beta)/d(dofs)
    zl = z / Ln[:, None]
    b1 = -zl
    b1[:, 2] += 1.0  # d(theta1_local)/d(dofs)
    b2 = -zl
    b2[:, 5] += 1.0
    force = N[:, None] * r + M1[:, None] * b1 + M2[:, None] * b2

    # K = B^T D B (material) + N/Ln z z^T + (M1 + M2)/Ln^2 (r z^T + z r^T) (geometric), as one
    # product W^T D W with W = [r, b1, b2, z] stacked: a single batched matmul.
    W = np.stack([r, b1, b2, z], axis=1)  # (m, 4, 6)
    D = np.zeros((m, 4, 4))
    D[:, 0, 0] = sec.EA / sec.L0
    D[:, 1, 1] = D[:, 2, 2] = 4.0 * k
    D[:, 1, 2] = D[:, 2, 1] = 2.0 * k
    D[:, 0, 3] = D[:, 3, 0] = (M1 + M2) / Ln**2
    D[:, 3, 3] = N / Ln
    stiffness = np.matmul(W.transpose(0, 2, 1), np.matmul(D, W))
    return ElementState(force=force, stiffness=stiffness, N=N, M1=M1, M2=M2)


def element_stress(state: ElementState, sec: Sections) -> np.ndarray:
    """(m,) peak fibre stress |N|/A + |M| c / I over both element ends, MPa."""
    moment = np.maximum(np.abs(state.M1), np.abs(state.M2))
    return np.abs(state.N) / sec.area + moment * sec.c_over_I


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2.0 * np.pi) - np.pi

"""Frictionless penalty contact between the front flank's outer surface and a rigid superquadric.

Each contact node carries a surface point offset by t/2 along its rotated section normal; the gap
is that point's exact signed distance to the object's contour. The object sits at `centre - delta e_x`
in the finger frame: closing the gripper by delta moves the object towards the finger.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..objects import Superquadric

__all__ = ["RigidContact", "ContactState", "penalty_law"]


def penalty_law(gap: np.ndarray, k: float, g0: float) -> tuple[np.ndarray, np.ndarray]:
    """Smoothed penalty: force k g0 softplus(-gap / g0) and its stiffness -d(force)/d(gap).

    It tends to k * (-gap) once the penetration exceeds a few g0 and to zero for gaps beyond a
    few g0, with no kink: Newton then converges quadratically instead of chattering on the active
    set. Beyond 40 g0 the force is exactly zero.

    Args:
        gap: (k,) signed gaps, mm.
        k: penalty stiffness, N/mm.
        g0: smoothing width, mm.
    Returns:
        (force (k,) N >= 0, stiffness (k,) N/mm >= 0).
    """
    x = -gap / g0
    force = k * g0 * np.logaddexp(0.0, x)
    stiffness = k * 0.5 * (1.0 + np.tanh(0.5 * x))  # the logistic sigmoid, overflow-free
    far = x < -40.0
    force[far] = 0.0
    stiffness[far] = 0.0
    return force, stiffness


@dataclass(frozen=True)
class ContactState:
    """Contact at one (u, delta) state, on the k candidate nodes.

    Attributes:
        point: (k, 2) surface points in the finger frame, mm.
        gap: (k,) signed gaps, mm (negative = penetration).
        normal: (k, 2) outward object normals at the closest points.
        active: (k,) bool, nodes in contact (gap below the smoothing width).
        force: (k, 2) contact force on the finger at each point, N (zero where inactive).
        nodal: (k, 3) the same as generalised nodal loads [Fx N, Fy N, M N*mm].
        stiffness: (k, 3, 3) d(nodal)/d(node dofs) with the sign of a stiffness (to add to K).
        coupling: (k, 3) d(residual)/d(delta) on the node dofs.
        total: closing force = x-force the finger exerts on the object, N.
        total_slope: d(total)/d(delta) at fixed u, N/mm.
    """

    point: np.ndarray
    gap: np.ndarray
    normal: np.ndarray
    active: np.ndarray
    force: np.ndarray
    nodal: np.ndarray
    stiffness: np.ndarray
    coupling: np.ndarray
    total: float
    total_slope: float


@dataclass(frozen=True)
class RigidContact:
    """A rigid superquadric against the listed nodes.

    Args:
        shape: the object.
        centre: (2,) object centre in the finger frame before closing, mm.
        nodes: (k,) candidate node ids (the front flank).
        offset: (k,) distance from the beam axis to the contact surface, mm (t/2).
        penalty: penalty stiffness k, N/mm.
        smoothing: width g0 of the smoothed penalty law, mm (see `penalty_law`).
    """

    shape: Superquadric
    centre: np.ndarray
    nodes: np.ndarray
    offset: np.ndarray
    penalty: float
    smoothing: float

    def surface_points(self, X: np.ndarray, u: np.ndarray) -> np.ndarray:
        """(k, 2) contact-surface points in the finger frame for (n, 2) nodes X and (n, 3) u."""
        ids = self.nodes
        theta = u[ids, 2]
        return X[ids] + u[ids, :2] + self.offset[:, None] * np.column_stack([np.cos(theta), np.sin(theta)])

    def object_centre(self, delta: float) -> np.ndarray:
        """(2,) object centre in the finger frame after closing by delta mm."""
        return np.asarray(self.centre, dtype=float) - np.array([delta, 0.0])

    def state(self, X: np.ndarray, u: np.ndarray, delta: float) -> ContactState:
        """Gaps, forces and their derivatives at displacements u (n, 3) and closing delta (mm)."""
        ids = self.nodes
        theta = u[ids, 2]
        cos, sin = np.cos(theta), np.sin(theta)
        point = X[ids] + u[ids, :2] + self.offset[:, None] * np.column_stack([cos, sin])
        dist = self.shape.signed_distance(point - self.object_centre(delta))
        gap, n = dist.distance, dist.normal
        pressure, k = penalty_law(gap, self.penalty, self.smoothing)
        active = gap < self.smoothing
        force = pressure[:, None] * n  # along the outward normal: pushes the finger away
        tangent = np.column_stack([-n[:, 1], n[:, 0]])
        # The normal turns as the point slides: dn = kappa / (1 + kappa g) (t . dp) t.
        turn = dist.curvature / np.maximum(1.0 + dist.curvature * gap, 1e-3)
        # G maps node dofs to the surface point: dp = G [dux, duy, dtheta].
        g_theta = self.offset[:, None] * np.column_stack([-sin, cos])
        moment = g_theta[:, 0] * force[:, 0] + g_theta[:, 1] * force[:, 1]
        nodal = np.column_stack([force, moment])
        Gn = np.column_stack([n, g_theta[:, 0] * n[:, 0] + g_theta[:, 1] * n[:, 1]])  # G^T n
        Gt = np.column_stack([tangent, g_theta[:, 0] * tangent[:, 0] + g_theta[:, 1] * tangent[:, 1]])
        sliding = pressure * turn
        stiffness = k[:, None, None] * _outer(Gn, Gn) - sliding[:, None, None] * _outer(Gt, Gt)
        # d(moment)/d(theta) from the rotating offset, with the sign of a stiffness.
        stiffness[:, 2, 2] += self.offset * (cos * force[:, 0] + sin * force[:, 1])
        coupling = (k * n[:, 0])[:, None] * Gn - (sliding * tangent[:, 0])[:, None] * Gt
        total = float(-np.sum(pressure * n[:, 0]))
        total_slope = float(np.sum(k * n[:, 0] ** 2 - sliding * tangent[:, 0] ** 2))
        return ContactState(point, gap, n, active, force, nodal, stiffness, coupling, total, total_slope)


def _outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[:, :, None] * b[:, None, :]

"""Frictionless penalty contact between the front flank and a rigid superquadric.

The flank's outer surface lies t/2 from its axis, so the surface touches the object exactly when
the axis touches the object grown by t/2 (a Minkowski sum). We therefore measure the gap of points
on the flank axis as signed distance to the contour minus t/2: that distance is smooth outside the
object even where the contour has a sharp point (e2 > 1), so Newton sees no kinks. Contact points
are the nodes and `n_sub - 1` equally spaced points inside each flank element (linear chord).

The object sits at `centre - delta e_x` in the finger frame: closing the base by delta moves the
object towards the finger.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..objects import Superquadric

__all__ = ["RigidContact", "ContactState", "penalty_law"]


def penalty_law(gap: np.ndarray, k: float, g0: float) -> tuple[np.ndarray, np.ndarray]:
    """Smoothed penalty: force k g0 softplus(-gap / g0) and its stiffness -d(force)/d(gap).

    It tends to k * (-gap) once the penetration exceeds a few g0 and to zero for gaps beyond a
    few g0, with no kink: Newton then converges quadratically instead of chattering on an active
    set. Beyond 40 g0 the force is exactly zero.

    Args:
        gap: (p,) signed gaps, mm.
        k: penalty stiffness, N/mm.
        g0: smoothing width, mm.
    Returns:
        (force (p,) N >= 0, stiffness (p,) N/mm >= 0).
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
    """Contact at one (u, delta) state, on the p contact points of the k flank elements.

    Attributes:
        point: (p, 2) contact points on the flank axis, finger frame, mm.
        gap: (p,) signed gaps of the flank surface, mm (negative = penetration).
        normal: (p, 2) outward object normals at the closest contour points.
        active: (p,) bool, points in contact (gap below the smoothing width).
        force: (p, 2) contact force on the finger at each point, N.
        element_force: (k, 6) those forces lumped on the element dofs.
        element_stiffness: (k, 6, 6) their tangent, to add to the element stiffness.
        element_coupling: (k, 6) d(residual)/d(delta) on the element dofs.
        total: closing force = x-force the finger exerts on the object, N.
        total_slope: d(total)/d(delta) at fixed u, N/mm.
        phi: (p,) polar angles of the closest contour points (warm start for the next state).
    """

    point: np.ndarray
    gap: np.ndarray
    normal: np.ndarray
    active: np.ndarray
    force: np.ndarray
    element_force: np.ndarray
    element_stiffness: np.ndarray
    element_coupling: np.ndarray
    total: float
    total_slope: float
    phi: np.ndarray


@dataclass(frozen=True)
class RigidContact:
    """A rigid superquadric against a chain of flank elements.

    Args:
        shape: the object.
        centre: (2,) object centre in the finger frame before closing, mm.
        elements: (k, 2) node ids of the flank elements in chain order base to tip, as stored
            in the frame (an element may run either way along the chain).
        element_ids: (k,) their row in the frame's element table.
        radius: (k,) distance from the beam axis to the contact surface, mm (t/2).
        penalty: penalty stiffness k, N/mm.
        smoothing: width g0 of the smoothed penalty law, mm (see `penalty_law`).
        n_sub: contact points per element (its first node and n_sub - 1 interior points).
    """

    shape: Superquadric
    centre: np.ndarray
    elements: np.ndarray
    element_ids: np.ndarray
    radius: np.ndarray
    penalty: float
    smoothing: float
    n_sub: int = 2

    def __post_init__(self) -> None:
        e = np.asarray(self.elements)
        k = len(e)
        # An element runs with the chain when its far node j is shared with the next element.
        forward = np.ones(k, dtype=bool)
        if k > 1:
            forward[:-1] = (e[:-1, 1] == e[1:, 0]) | (e[:-1, 1] == e[1:, 1])
            forward[-1] = (e[-1, 0] == e[-2, 0]) | (e[-1, 0] == e[-2, 1])
        xi = np.r_[np.tile(np.arange(self.n_sub) / self.n_sub, k), 1.0]  # the tip closes the chain
        owner = np.r_[np.repeat(np.arange(k), self.n_sub), k - 1]
        object.__setattr__(self, "_owner", owner)
        object.__setattr__(self, "_wj", np.where(forward[owner], xi, 1.0 - xi))

    @property
    def owner(self) -> np.ndarray:
        """(p,) element row (0..k-1) of each contact point."""
        return self._owner  # type: ignore[attr-defined]

    @property
    def weight(self) -> np.ndarray:
        """(p,) weight of each element's far node j at each contact point (1 - weight on node i)."""
        return self._wj  # type: ignore[attr-defined]

    def points(self, X: np.ndarray, u: np.ndarray) -> np.ndarray:
        """(p, 2) contact points on the deformed flank axis for (n, 2) nodes X and (n, 3) u."""
        x = X + u[:, :2]
        e = self.elements[self.owner]
        w = self.weight[:, None]
        return (1.0 - w) * x[e[:, 0]] + w * x[e[:, 1]]

    def _lump(self, values: np.ndarray) -> np.ndarray:
        """Sum per-point values (p, ...) into their elements (k, ...); the tip goes to the last."""
        k = len(self.elements)
        out = values[:-1].reshape((k, self.n_sub) + values.shape[1:]).sum(axis=1)
        out[-1] += values[-1]
        return out

    def object_centre(self, delta: float) -> np.ndarray:
        """(2,) object centre in the finger frame after closing by delta mm."""
        return np.asarray(self.centre, dtype=float) - np.array([delta, 0.0])

    def gaps(self, X: np.ndarray, u: np.ndarray, delta: float) -> np.ndarray:
        """(p,) surface gaps, mm, without forces (for first-touch searches)."""
        radius = self.radius[self.owner]
        return self.shape.signed_distance(self.points(X, u) - self.object_centre(delta)).distance - radius

    def state(self, X: np.ndarray, u: np.ndarray, delta: float, near: ContactState | None = None) -> ContactState:
        """Gaps, forces and their derivatives at displacements u (n, 3) and closing delta (mm).

        `near`, a state at nearby (u, delta), warm-starts the closest-point search.
        """
        owner, w = self.owner, self.weight
        radius = self.radius[owner]
        point = self.points(X, u)
        start = None if near is None else near.phi
        dist = self.shape.signed_distance(point - self.object_centre(delta), start=start)
        gap = dist.distance - radius
        n = dist.normal
        pressure, k = penalty_law(gap, self.penalty, self.smoothing)
        force = pressure[:, None] * n  # along the outward normal: pushes the finger away
        t = np.column_stack([-n[:, 1], n[:, 0]])
        # Level sets of the distance have curvature kappa / (1 + kappa d): the normal turns by
        # that much per mm the point slides, which softens the contact tangentially.
        d = np.maximum(dist.distance, 1e-9)
        turn = dist.curvature / np.maximum(1.0 + dist.curvature * d, 1e-9)
        slide = pressure * turn
        k_point = k[:, None, None] * _outer(n, n) - slide[:, None, None] * _outer(t, t)  # (p, 2, 2)
        c_point = (k * n[:, 0])[:, None] * n - (slide * t[:, 0])[:, None] * t  # (p, 2)

        # Lump onto element dofs [ux_i, uy_i, th_i, ux_j, uy_j, th_j] with weights (1 - w, w).
        wi, wj = 1.0 - w, w
        ef = np.zeros((len(self.elements), 6))
        ef[:, 0:2] = self._lump(wi[:, None] * force)
        ef[:, 3:5] = self._lump(wj[:, None] * force)
        ek = np.zeros((len(self.elements), 6, 6))
        for a, wa in ((0, wi), (3, wj)):
            for b, wb in ((0, wi), (3, wj)):
                ek[:, a : a + 2, b : b + 2] = self._lump((wa * wb)[:, None, None] * k_point)
        ec = np.zeros((len(self.elements), 6))
        ec[:, 0:2] = self._lump(wi[:, None] * c_point)
        ec[:, 3:5] = self._lump(wj[:, None] * c_point)
        return ContactState(
            point=point,
            gap=gap,
            normal=n,
            active=gap < self.smoothing,
            force=force,
            element_force=ef,
            element_stiffness=ek,
            element_coupling=ec,
            total=float(-np.sum(pressure * n[:, 0])),
            total_slope=float(np.sum(k * n[:, 0] ** 2 - slide * t[:, 0] ** 2)),
            phi=dist.phi,
        )


def _outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[:, :, None] * b[:, None, :]

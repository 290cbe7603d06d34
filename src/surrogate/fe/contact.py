"""Frictionless penalty contact between the front flank and a rigid superquadric.

The flank's outer surface lies t/2 from its axis, so the surface touches the object exactly when
the axis touches the object grown by t/2 (a Minkowski sum). We therefore measure the gap of points
on the flank axis as signed distance to the contour minus t/2: that distance is smooth outside the
object even where the contour has a sharp point (e2 > 1), so Newton sees no kinks. Contact points
are the nodes and equally spaced points inside each flank element, on the element's
deformed (cubic Hermite) axis, so the surface is smooth across nodes and a force between nodes
loads the element consistently (see `_hermite`).

The object sits at `centre - delta e_x` in the finger frame: closing the base by delta moves the
object towards the finger.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import Frame
from ..objects import ContourDistance, Superquadric
from ._contact_kernel import contact_kernel
from ._hermite import CUTOFF_WIDTHS, axis_points

__all__ = ["RigidContact", "ContactState", "penalty_law"]


def penalty_law(gap: np.ndarray, k: float, g0: float) -> tuple[np.ndarray, np.ndarray]:
    """Smoothed penalty: force k g0 softplus(-gap / g0) and its stiffness -d(force)/d(gap).

    It tends to k * (-gap) once the penetration exceeds a few g0 and to zero for gaps beyond a
    few g0, with no kink: Newton then converges quadratically instead of chattering on an active
    set. Beyond CUTOFF_WIDTHS (30) g0 the force is exactly zero.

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
    far = x < -CUTOFF_WIDTHS
    force[far] = 0.0
    stiffness[far] = 0.0
    return force, stiffness


@dataclass(frozen=True)
class ContactState:
    """Contact at one (u, delta) state, on the p contact points of the k flank elements.

    Attributes:
        point: (p, 2) contact points on the flank axis, finger frame, mm.
        gap: (p,) signed gaps of the flank surface, mm (negative = penetration); exact within
            CUTOFF_WIDTHS smoothing widths of contact, an upper bound beyond.
        normal: (p, 2) outward object normals at the closest contour points.
        active: (p,) bool, points in contact: gap below 5 smoothing widths, where the smoothed
            law still carries a share of the force.
        force: (p, 2) contact force on the finger at each point, N.
        element_force: (k, 6) those forces lumped on the element dofs.
        element_stiffness: (k, 6, 6) their tangent, to add to the element stiffness.
        element_coupling: (k, 6) d(residual)/d(delta) on the element dofs.
        total: closing force = x-force the finger exerts on the object, N.
        total_slope: d(total)/d(delta) at fixed u, N/mm.
        distance: the closest contour points behind the gaps (warm start for the next state).
        clearance: (p,) lower bound of each point's distance to the contour, mm.
        jacobian: (p, 2, 6) d(point)/d(element dofs).
        delta: the closing it was evaluated at, mm.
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
    distance: ContourDistance
    clearance: np.ndarray
    jacobian: np.ndarray
    delta: float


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
        per_element: (k,) contact points per element: its first node (along the chain) and
            per_element - 1 equally spaced interior points; the tip node closes the chain.
            Their spacing must resolve the sharpest feature of the object grown by t/2.
    """

    shape: Superquadric
    centre: np.ndarray
    elements: np.ndarray
    element_ids: np.ndarray
    radius: np.ndarray
    penalty: float
    smoothing: float
    per_element: np.ndarray

    def __post_init__(self) -> None:
        e = np.asarray(self.elements)
        k = len(e)
        counts = np.asarray(self.per_element, dtype=np.int64)
        if counts.shape != (k,) or np.any(counts < 1):
            raise ValueError(f"per_element of shape {counts.shape}: expected ({k},) counts >= 1")
        # An element runs with the chain when its far node j is shared with the next element.
        forward = np.ones(k, dtype=bool)
        if k > 1:
            forward[:-1] = (e[:-1, 1] == e[1:, 0]) | (e[:-1, 1] == e[1:, 1])
            forward[-1] = (e[-1, 0] == e[-2, 0]) | (e[-1, 0] == e[-2, 1])
        owner = np.r_[np.repeat(np.arange(k), counts), k - 1]
        first = np.repeat(np.cumsum(counts) - counts, counts)
        xi = np.r_[(np.arange(counts.sum()) - first) / counts[owner[:-1]], 1.0]  # the tip closes the chain
        object.__setattr__(self, "_owner", owner)
        object.__setattr__(self, "_wj", np.where(forward[owner], xi, 1.0 - xi))
        object.__setattr__(self, "_point_radius", np.ascontiguousarray(np.asarray(self.radius, dtype=float)[owner]))

    @classmethod
    def on_flank(
        cls,
        frame: Frame,
        shape: Superquadric,
        centre: np.ndarray,
        penalty: float,
        smoothing: float,
        spacing: float | np.ndarray,
    ) -> RigidContact:
        """Contact of `shape` with the frame's front flank, points at most `spacing` mm apart (one
        value, or one per element of frame.front_elements)."""
        ids = frame.front_elements
        spacing = np.broadcast_to(np.asarray(spacing, dtype=float), ids.shape)
        counts = np.maximum(1, np.ceil(frame.lengths[ids] / spacing - 1e-9)).astype(np.int64)
        return cls(
            shape,
            np.asarray(centre, dtype=float),
            frame.elements[ids],
            ids,
            frame.thickness[ids] / 2,
            penalty,
            smoothing,
            counts,
        )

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
        return axis_points(X, u, self.elements, self.owner, self.weight)[0]

    def object_centre(self, delta: float) -> np.ndarray:
        """(2,) object centre in the finger frame after closing by delta mm."""
        return np.asarray(self.centre, dtype=float) - np.array([delta, 0.0])

    def gaps(
        self,
        X: np.ndarray,
        u: np.ndarray,
        delta: float,
        near: ContourDistance | None = None,
        exact: np.ndarray | None = None,
    ) -> ContourDistance:
        """Closest contour points of the contact points, without forces (for first-touch searches).

        `near` warm-starts the search; where `exact` (p,) is False its closest points are kept
        (see Superquadric.signed_distance). Returns the ContourDistance; its `distance` minus the
        radius is the surface gap.
        """
        return self.shape.signed_distance(self.points(X, u) - self.object_centre(delta), start=near, exact=exact)

    def state(
        self,
        X: np.ndarray,
        u: np.ndarray,
        delta: float,
        near: ContactState | None = None,
        seed: ContourDistance | None = None,
    ) -> ContactState:
        """Gaps, forces and their derivatives at displacements u (n, 3) and closing delta (mm).

        `near`, a state at nearby (u, delta), warm-starts the closest-point search; without one,
        `seed` (closest contour points of nearby points, as `gaps` returns) does.
        """
        n = len(self.owner)
        if near is not None:
            start, near_point, near_clearance, shift = (
                near.distance,
                near.point,
                near.clearance,
                abs(delta - near.delta),
            )
        else:
            start, near_point, near_clearance, shift = seed, np.zeros((n, 2)), np.full(n, -np.inf), 0.0
        centre = self.object_centre(delta)
        if start is None:
            vertex, phi = self.shape.nearest_vertex(self.points(X, u) - centre), np.full(n, np.nan)
            prev = (np.zeros(n), np.zeros((n, 2)), np.zeros((n, 2)), np.zeros(n), np.full((n, 6), np.nan))
        else:
            vertex, phi = np.full(n, -1, dtype=np.int64), start.phi
            prev = (start.distance, start.closest, start.normal, start.curvature, start.jet)
        shape = self.shape
        point, J, signed, closest, normal, curvature, phi, jet, clearance, gap, force, ef, ek, ec, total, slope = (
            contact_kernel(
                X,
                u,
                self.elements,
                self.owner,
                self.weight,
                self._point_radius,  # type: ignore[attr-defined]
                centre,
                vertex,
                shape.vertex_angles,
                near_point,
                near_clearance,
                shift,
                phi,
                *prev,
                shape.a1,
                shape.a2,
                2.0 / shape.e2,
                self.penalty,
                self.smoothing,
            )
        )
        dist = ContourDistance(signed, closest, normal, curvature, phi, jet)
        return ContactState(
            point=point,
            gap=gap,
            normal=normal,
            active=gap < 5.0 * self.smoothing,
            force=force,
            element_force=ef,
            element_stiffness=ek,
            element_coupling=ec,
            total=total,
            total_slope=slope,
            distance=dist,
            clearance=clearance,
            jacobian=J,
            delta=delta,
        )

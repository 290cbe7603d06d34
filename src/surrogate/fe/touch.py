"""Where the undeformed finger first touches the object, and how far one step may drive the flank into it."""

from __future__ import annotations

import numpy as np

from ..objects import ContourDistance
from ._hermite import penetration_fraction
from .assembly import DOF
from .contact import ContactState, RigidContact
from .solver import Structure

__all__ = ["first_touch", "penetration_step", "touching"]


def penetration_step(cs: ContactState, contact: RigidContact, du: np.ndarray, d_delta: float, cap: float) -> float:
    """Step fraction that keeps every node's linearised gap above -cap (mm).

    A full Newton step from a state with few contacts can drive far more surface into the object
    than any final state could hold (one node carrying the whole force penetrates F/k); the huge
    penalty forces that follow throw Newton off. Nodes already deeper than the cap are left alone.
    """
    return penetration_fraction(contact.elements, contact.owner, cs.jacobian, cs.normal, cs.gap, du, d_delta, cap)


def first_touch(st: Structure, contact: RigidContact, max_iter: int = 60) -> float:
    """Closing delta (mm) at which the undeformed finger first touches the object (see `touching`)."""
    return touching(st, contact, max_iter)[0]


def touching(st: Structure, contact: RigidContact, max_iter: int = 60) -> tuple[float, ContourDistance]:
    """Closing delta (mm) at which the undeformed finger first touches the object, and the closest
    contour points of the contact points last found (exact near the object; a warm start for the
    first state there).

    Moving the object by the smallest gap cannot make any point penetrate, so the iteration
    delta += min(gap) approaches the first touch from below. A move by s changes no distance by
    more than s, so only the points that may still hold the smallest gap are measured exactly.
    """
    u = np.zeros((st.n_nodes, DOF))
    X = st.frame.nodes
    radius = contact.radius[contact.owner]
    delta = 0.0
    # The nearest polyline vertices first: their distances bound each point's from above, and
    # from below less the most a vertex can lie from the contour's nearest point (half the
    # vertex spacing; a convex contour in its bounding box is at most 4 (a1 + a2) round).
    shape = contact.shape
    found = contact.gaps(X, u, delta, exact=np.zeros(len(radius), dtype=bool))
    sag = 4.0 * (shape.a1 + shape.a2) / len(shape.vertex_angles)
    lower = found.distance - radius - sag  # (p,) lower bounds of the gaps, mm
    exact = lower <= np.min(found.distance - radius)
    found = contact.gaps(X, u, delta, near=found, exact=exact)
    gap = found.distance - radius
    lower[exact] = gap[exact]
    if np.min(gap) < 0:
        raise ValueError(f"the object overlaps the undeformed finger by {-np.min(gap):.3g} mm: increase the gap")
    for _ in range(max_iter):
        step = float(np.min(gap))
        if step < 1e-10:
            break
        delta += step
        # The point that held the smallest gap now has one of at most `step`: a point whose
        # gap is surely larger cannot hold the new smallest, and keeps its upper bound.
        lower -= step
        exact = lower <= step
        found = contact.gaps(X, u, delta, near=found, exact=exact)
        gap = found.distance - radius
        lower[exact] = gap[exact]
    return delta, found

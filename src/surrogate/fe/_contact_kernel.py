"""One compiled pass for the contact state: points on the deformed flank axis, their closest points
on the superellipse, and the penalty loads.

`RigidContact.state` runs it at every Newton evaluation. Chained from Python, its three kernels and
the array arithmetic between them cost about as much again as the kernels themselves.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._superellipse import closest_points
from ._hermite import CUTOFF_WIDTHS, axis_points, penalty_loads


@njit(cache=True)
def contact_kernel(
    X: np.ndarray,
    u: np.ndarray,
    elements: np.ndarray,
    owner: np.ndarray,
    xi: np.ndarray,
    radius: np.ndarray,
    centre: np.ndarray,
    vertex: np.ndarray,
    grid: np.ndarray,
    near_point: np.ndarray,
    near_clearance: np.ndarray,
    near_shift: float,
    start: np.ndarray,
    prev_distance: np.ndarray,
    prev_closest: np.ndarray,
    prev_normal: np.ndarray,
    prev_curvature: np.ndarray,
    prev_jet: np.ndarray,
    a1: float,
    a2: float,
    q: float,
    penalty: float,
    smoothing: float,
):
    """Everything RigidContact.state returns, for p contact points on k flank elements.

    Args:
        X, u, elements, owner, xi: as `axis_points`; radius: (p,) axis-to-surface distance, mm.
        centre: (2,) object centre in the finger frame after closing, mm.
        vertex: (p,) nearest polyline vertex of each point where start is NaN; grid: (m,) the
            polyline's polar angles (see `closest_points`).
        near_point, near_clearance: (p, 2) points and (p,) distance lower bounds of a nearby
            state (near_clearance -inf where there is none: every point is then exact);
            near_shift: how far the object moved since, mm.
        start, prev_*: the nearby state's closest angles (NaN where unknown) and answers
            (prev_jet: the contour's jet there, see `closest_points`).
        a1, a2, q: the superellipse; penalty, smoothing: k (N/mm) and g0 (mm) of the law.
    Returns:
        (point (p, 2), J (p, 2, 6), signed distance (p,), closest (p, 2), normal (p, 2),
        curvature (p,), phi (p,), jet (p, 6), clearance (p,), gap (p,), force (p, 2), element
        force (k, 6), element stiffness (k, 6, 6), element coupling (k, 6), total N, total slope N/mm).
    """
    point, J, aux = axis_points(X, u, elements, owner, xi)
    n = point.shape[0]
    local = np.empty((n, 2))
    exact = np.empty(n, dtype=np.bool_)
    bound = np.empty(n)
    for i in range(n):
        local[i, 0], local[i, 1] = point[i, 0] - centre[0], point[i, 1] - centre[1]
        # The distance is 1-Lipschitz: a point that was far and moved little is still far, and
        # carries no force: its closest point is not sought again.
        moved = math.hypot(point[i, 0] - near_point[i, 0], point[i, 1] - near_point[i, 1]) + near_shift
        bound[i] = near_clearance[i] - moved
        if bound[i] > -math.inf and prev_distance[i] >= 0.0:
            # The object is convex (e2 <= 2): it lies behind the tangent line at the nearby
            # state's closest point, so a point is at least its height above that line away.
            # Flank points slide along the object more than they approach it, which this bound
            # does not charge them for.
            ex, ey = local[i, 0] - prev_closest[i, 0], local[i, 1] - prev_closest[i, 1]
            bound[i] = max(bound[i], ex * prev_normal[i, 0] + ey * prev_normal[i, 1])
        exact[i] = bound[i] <= radius[i] + CUTOFF_WIDTHS * smoothing
    inside_before = prev_distance < 0.0
    dist, closest, normal, curvature, phi, inside, jet = closest_points(
        local, vertex, grid, start, exact, prev_closest, prev_normal, prev_curvature, inside_before, prev_jet, a1, a2, q
    )
    signed = np.empty(n)
    clearance = np.empty(n)
    gap = np.empty(n)
    turn = np.empty(n)
    for i in range(n):
        signed[i] = -dist[i] if inside[i] else dist[i]
        # A lower bound of the distance: exact where computed, else the bound that spared the search.
        clearance[i] = dist[i] if exact[i] else bound[i]
        gap[i] = signed[i] - radius[i]
        # Level sets of the distance have curvature kappa / (1 + kappa d): the normal turns by
        # that much per mm the point slides, which softens the contact tangentially.
        d = max(signed[i], 1e-9)
        turn[i] = curvature[i] / max(1.0 + curvature[i] * d, 1e-9)
    force, ef, ek, ec, total, total_slope = penalty_loads(
        owner, elements.shape[0], J, aux, gap, normal, turn, penalty, smoothing
    )
    return point, J, signed, closest, normal, curvature, phi, jet, clearance, gap, force, ef, ek, ec, total, total_slope

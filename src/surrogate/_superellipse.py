"""Compiled kernels for the superellipse |x/a1|^q + |y/a2|^q = 1 (q = 2/e2) in polar form.

The contour is c(phi) = r(phi) (cos phi, sin phi) with r = s^(-1/q), s = |cos/a1|^q + |sin/a2|^q.
Contact asks for the closest contour point of ~100 points per Newton iteration, thousands of
times per grasp: a scalar loop compiled by numba costs microseconds where numpy's per-call
overhead costs a millisecond.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_TINY = 1e-150
# A warm start may settle this many grid spacings away: a contact point slides along the contour
# by more than one spacing (1024 vertices) in a fifth of the calls, and a Newton step that far is
# still a step to the minimum in reach of the start, as the bracketed walk would find.
_WARM_WINDOW = 16.0
# rad: after a Newton step s the error is of order s^2 times the slope's relative curvature, here
# below 1e-12 rad (a closest point 1e-10 mm off along a 50 mm contour): far inside the FE tolerance.
_SETTLED = 1e-7


@njit(cache=True)
def polar_point(phi: float, a1: float, a2: float, q: float) -> tuple[float, float, float, float, float, float]:
    """c(phi), dc/dphi and d2c/dphi2 as (cx, cy, dcx, dcy, ddcx, ddcy)."""
    cos, sin = math.cos(phi), math.sin(phi)
    ax = max(abs(cos) / a1, _TINY)
    ay = max(abs(sin) / a2, _TINY)
    # u^(q-2) first, then u^(q-1) and u^q by multiplication: q < 2 (e2 > 1) makes it blow up at
    # the axis points, where such contours have infinite curvature.
    px, py = ax ** (q - 2.0), ay ** (q - 2.0)
    A, B = px * ax * ax, py * ay * ay
    sc = 1.0 if cos >= 0.0 else -1.0
    ss = 1.0 if sin >= 0.0 else -1.0
    dA = -q * px * ax * sc * sin / a1
    dB = q * py * ay * ss * cos / a2
    ddA = q * (q - 1.0) * px * sin * sin / (a1 * a1) - q * A
    ddB = q * (q - 1.0) * py * cos * cos / (a2 * a2) - q * B
    S, dS, ddS = A + B, dA + dB, ddA + ddB
    r = S ** (-1.0 / q)
    dr = -(1.0 / q) * r / S * dS
    ddr = -(1.0 / q) * (r / S) * (ddS - (1.0 / q + 1.0) * dS * dS / S)
    return (
        r * cos,
        r * sin,
        dr * cos - r * sin,
        dr * sin + r * cos,
        (ddr - r) * cos - 2.0 * dr * sin,
        (ddr - r) * sin + 2.0 * dr * cos,
    )


@njit(cache=True)
def polar_points(phi: np.ndarray, a1: float, a2: float, q: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(n, 2) arrays c, dc/dphi, d2c/dphi2 at the angles phi (n,)."""
    n = phi.shape[0]
    c, dc, ddc = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    for i in range(n):
        c[i, 0], c[i, 1], dc[i, 0], dc[i, 1], ddc[i, 0], ddc[i, 1] = polar_point(phi[i], a1, a2, q)
    return c, dc, ddc


@njit(cache=True)
def contour_points(phi: np.ndarray, a1: float, a2: float, q: float) -> np.ndarray:
    """(n, 2) contour points c at the angles phi (n,): `polar_points`' first array, to the bit,
    without the derivatives (the arc-length polyline and the seed vertices need only points)."""
    n = phi.shape[0]
    c = np.empty((n, 2))
    for i in range(n):
        cos, sin = math.cos(phi[i]), math.sin(phi[i])
        ax = max(abs(cos) / a1, _TINY)
        ay = max(abs(sin) / a2, _TINY)
        r = (ax ** (q - 2.0) * ax * ax + ay ** (q - 2.0) * ay * ay) ** (-1.0 / q)  # as polar_point
        c[i, 0], c[i, 1] = r * cos, r * sin
    return c


@njit(cache=True)
def _slope(phi: float, px: float, py: float, a1: float, a2: float, q: float) -> tuple[float, float]:
    """d/dphi and d2/dphi2 of |c(phi) - p|^2 / 2."""
    cx, cy, dx, dy, ddx, ddy = polar_point(phi, a1, a2, q)
    return _jet_slope(cx, cy, dx, dy, ddx, ddy, px, py)


@njit(cache=True)
def _jet_slope(
    cx: float, cy: float, dx: float, dy: float, ddx: float, ddy: float, px: float, py: float
) -> tuple[float, float]:
    """`_slope` from the contour's jet (c, dc/dphi, d2c/dphi2) at the angle, as `polar_point` gives it."""
    ex, ey = cx - px, cy - py
    return ex * dx + ey * dy, dx * dx + dy * dy + ex * ddx + ey * ddy


@njit(cache=True)
def _bracketed_newton(
    px: float, py: float, lo: float, hi: float, phi: float, a1: float, a2: float, q: float, max_iter: int
) -> tuple[float, bool]:
    """Safeguarded Newton for the closest angle in [lo, hi]; (phi, True) when the bracket holds it."""
    f_lo, _ = _slope(lo, px, py, a1, a2, q)
    f_hi, _ = _slope(hi, px, py, a1, a2, q)
    if not (f_lo <= 0.0 <= f_hi):
        return phi, False
    ftol = 1e-14 * max(a1, a2) ** 2  # |f| is about |c - p| |c'|, mm^2 per rad
    last = hi - lo
    for _ in range(max_iter):
        f, curve = _slope(phi, px, py, a1, a2, q)
        if abs(f) <= ftol or hi - lo < 1e-15:
            return phi, True
        if f < 0.0:
            lo = phi
        else:
            hi = phi
        step = -f / curve if curve > 0.0 else math.inf
        trial = phi + step
        # Bisect where Newton leaves the bracket, fails to halve its previous move, or stalls
        # (a huge curvature next to an e2 > 1 axis point shrinks the step to nothing).
        if not (lo < trial < hi) or 2.0 * abs(step) > last or abs(step) < 1e-15:
            trial = 0.5 * (lo + hi)
        last = abs(trial - phi)
        phi = trial
    return phi, True


@njit(cache=True)
def _warm_newton(
    px: float, py: float, phi: float, window: float, a1: float, a2: float, q: float, jet: np.ndarray
) -> tuple[float, bool]:
    """Plain Newton from a nearby earlier answer; (phi, True) when it settles within `window` rad of it.

    jet: (6,) the contour's jet at phi as `polar_point` gives it (NaN where not known), which
    spares the first evaluation; on return it holds the jet at the returned angle where Newton
    ended on an evaluated one (the final pass then reuses it), else NaN.
    """
    ftol = 1e-14 * max(a1, a2) ** 2
    start = phi
    known = math.isfinite(jet[0])
    for _ in range(6):
        if known:
            cx, cy, dx, dy, ddx, ddy = jet[0], jet[1], jet[2], jet[3], jet[4], jet[5]
        else:
            cx, cy, dx, dy, ddx, ddy = polar_point(phi, a1, a2, q)
        f, curve = _jet_slope(cx, cy, dx, dy, ddx, ddy, px, py)
        if abs(f) <= ftol:
            jet[0], jet[1], jet[2], jet[3], jet[4], jet[5] = cx, cy, dx, dy, ddx, ddy
            return phi, abs(phi - start) <= window and curve > 0.0
        known = False
        jet[0] = math.nan
        if not curve > 0.0:
            return phi, False
        step = f / curve
        phi -= step
        if abs(phi - start) > window:
            return phi, False
        if abs(step) <= _SETTLED:
            return phi, True  # the check at the new angle would only confirm it
    return phi, False


@njit(cache=True)
def _bracket(px: float, py: float, grid: np.ndarray, k: int, a1: float, a2: float, q: float) -> tuple[float, float]:
    """Neighbouring grid angles (lo, hi) across which d/dphi |c - p|^2 turns from - to +.

    Walks downhill along the polyline from vertex k; the distance along a convex contour seen from
    outside has one minimum, so the walk ends at the closest point's bracket.
    """
    m = grid.shape[0]
    two_pi = 2.0 * math.pi
    f, _ = _slope(grid[k % m], px, py, a1, a2, q)
    step = 1 if f < 0.0 else -1
    for _ in range(m):
        k2 = k + step
        f2, _ = _slope(grid[k2 % m] + two_pi * (k2 // m), px, py, a1, a2, q)
        if (f2 >= 0.0) if step > 0 else (f2 <= 0.0):
            lo, hi = (k, k2) if step > 0 else (k2, k)
            return grid[lo % m] + two_pi * (lo // m), grid[hi % m] + two_pi * (hi // m)
        k = k2
    return math.nan, math.nan


@njit(cache=True)
def closest_points(
    p: np.ndarray,
    vertex: np.ndarray,
    grid: np.ndarray,
    start: np.ndarray,
    exact: np.ndarray,
    prev_closest: np.ndarray,
    prev_normal: np.ndarray,
    prev_curvature: np.ndarray,
    prev_inside: np.ndarray,
    prev_jet: np.ndarray,
    a1: float,
    a2: float,
    q: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Closest contour points of p (n, 2).

    Args:
        p: (n, 2) points in the object frame, mm.
        vertex: (n,) nearest polyline vertex of each point (-1 where start is known instead).
        grid: (m,) polar angles of the polyline's vertices, increasing in [0, 2 pi).
        start: (n,) earlier closest angles (NaN where unknown), tried first (a warm Newton
            that may settle up to _WARM_WINDOW grid steps away).
        exact: (n,) bool; where False and start is known, the earlier closest point is kept:
            it lies on the contour, so the distance to it is an upper bound (for far points);
            where False and start is not known, the nearest vertex's contour point is taken.
        prev_closest, prev_normal, prev_curvature, prev_inside: the earlier answers at `start`
            (read where exact is False).
        prev_jet: (n, 6) the contour's jet at `start` as `polar_point` gives it (NaN rows where
            not known): a warm start's first Newton evaluation. It must be this contour's.
    Returns:
        (distance (n,) unsigned, closest (n, 2), normal (n, 2) outward, curvature (n,), phi (n,),
        inside (n,) bool: strictly inside the contour, |x/a1|^q + |y/a2|^q < 1,
        jet (n, 6) at phi, for the next call's prev_jet).
    """
    n, m = p.shape[0], grid.shape[0]
    two_pi = 2.0 * math.pi
    spacing = two_pi / m
    phi = np.empty(n)
    jet = np.full((n, 6), math.nan)  # where known after the search: the jet at phi[i]
    for i in range(n):
        px, py = p[i, 0], p[i, 1]
        if math.isfinite(start[i]):
            phi[i] = start[i]
            jet[i] = prev_jet[i]
            if not exact[i]:
                continue
            found, ok = _warm_newton(px, py, start[i], _WARM_WINDOW * spacing, a1, a2, q, jet[i])
            if not ok:
                jet[i, 0] = math.nan
                found, ok = _bracketed_newton(px, py, start[i] - spacing, start[i] + spacing, start[i], a1, a2, q, 60)
            if ok:
                phi[i] = found
                continue
            k = min(np.searchsorted(grid, start[i] % two_pi), m - 1)
        else:
            k = vertex[i]
            if not exact[i]:
                phi[i] = grid[k]  # the nearest vertex's angle: its contour point bounds the distance
                continue
        # From the nearest vertex (or the stale start) walk downhill to the bracket.
        lo, hi = _bracket(px, py, grid, k, a1, a2, q)
        phi[i] = grid[k]
        if math.isfinite(lo):
            phi[i], _ = _bracketed_newton(px, py, lo, hi, 0.5 * (lo + hi), a1, a2, q, 60)

    dist, curvature = np.empty(n), np.empty(n)
    closest, normal = np.empty((n, 2)), np.empty((n, 2))
    inside = np.empty(n, dtype=np.bool_)
    corners = np.array([[a1, 0.0], [0.0, a2], [-a1, 0.0], [0.0, -a2]])
    for i in range(n):
        if not exact[i] and math.isfinite(start[i]):
            cx, cy = prev_closest[i, 0], prev_closest[i, 1]
            closest[i, 0], closest[i, 1] = cx, cy
            dist[i] = math.hypot(p[i, 0] - cx, p[i, 1] - cy)
            normal[i, 0], normal[i, 1] = prev_normal[i, 0], prev_normal[i, 1]
            curvature[i] = prev_curvature[i]
            inside[i] = prev_inside[i]  # a far point that moved less than its distance kept its side
            continue
        if math.isfinite(jet[i, 0]):  # the warm Newton's last evaluation was at phi[i]
            cx, cy, dx, dy, ddx, ddy = jet[i, 0], jet[i, 1], jet[i, 2], jet[i, 3], jet[i, 4], jet[i, 5]
        else:
            cx, cy, dx, dy, ddx, ddy = polar_point(phi[i], a1, a2, q)
            jet[i, 0], jet[i, 1], jet[i, 2], jet[i, 3], jet[i, 4], jet[i, 5] = cx, cy, dx, dy, ddx, ddy
        speed = math.hypot(dx, dy)
        kappa = (dx * ddy - dy * ddx) / speed**3
        nx, ny = dy / speed, -dx / speed  # counter-clockwise contour: right-hand normal points out
        ex, ey = p[i, 0] - cx, p[i, 1] - cy
        d = math.hypot(ex, ey)
        if q < 2.0:
            # e2 > 1: the axis points are corners (e2 = 2) or of infinite curvature, where
            # Newton cannot settle; they compete as closest points explicitly.
            for j in range(4):
                fx, fy = p[i, 0] - corners[j, 0], p[i, 1] - corners[j, 1]
                if fx * fx + fy * fy < d * d:
                    cx, cy, ex, ey, d, kappa = corners[j, 0], corners[j, 1], fx, fy, math.hypot(fx, fy), 1e12
        closest[i, 0], closest[i, 1] = cx, cy
        dist[i], curvature[i] = d, kappa
        # The side from the implicit function: near the pointed axis points of e2 > 1.5 the
        # contour's normal at the found angle is too rough to tell it (a sign wrong in 8% of
        # random points at e2 = 2).
        inside[i] = abs(p[i, 0] / a1) ** q + abs(p[i, 1] / a2) ** q < 1.0
        if d > 1e-9 * max(a1, a2):
            # Off the contour, (p - c) / |p - c| is the exact normal (up to the side), corners included.
            side = 1.0 if ex * nx + ey * ny >= 0.0 else -1.0
            nx, ny = side * ex / d, side * ey / d
        normal[i, 0], normal[i, 1] = nx, ny
    return dist, closest, normal, curvature, phi, inside, jet


@njit(cache=True)
def nearest_vertices(p: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """(n,) index of the vertex of a closed convex polyline (m, 2) nearest each point of p (n, 2).

    Every sixteenth vertex first, then the vertices within sixteen of the best: the distance
    along a convex contour has one minimum seen from outside, and from inside the sampling is
    dense enough (64 samples or more round the contour) not to miss the nearest stretch.
    """
    n, m = p.shape[0], vertices.shape[0]
    stride = 16 if m >= 64 * 16 else 1
    out = np.empty(n, dtype=np.int64)
    for i in range(n):
        best, best_d = 0, math.inf
        for k in range(0, m, stride):
            d = (vertices[k, 0] - p[i, 0]) ** 2 + (vertices[k, 1] - p[i, 1]) ** 2
            if d < best_d:
                best, best_d = k, d
        centre = best
        for j in range(centre - stride, centre + stride + 1):
            k = j % m
            d = (vertices[k, 0] - p[i, 0]) ** 2 + (vertices[k, 1] - p[i, 1]) ** 2
            if d < best_d:
                best, best_d = k, d
        out[i] = best
    return out

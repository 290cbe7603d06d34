"""Compiled kernels for contact points on the deformed beam axis (cubic Hermite, co-rotated).

A point at fraction xi along element (i, j) sits on the element's deformed axis,
    p = x_i + xi a + h(xi) R a,   a = x_j - x_i,   R = rotation by +90 degrees,
    h = N1(xi) theta1 + N2(xi) theta2,   N1 = xi (1 - xi)^2,   N2 = -xi^2 (1 - xi),
with theta1, theta2 the end rotations relative to the chord, as in the element itself. A force f at
p then loads the element dofs [ux_i, uy_i, th_i, ux_j, uy_j, th_j] by J^T f with J = dp/d(dofs);
that is the consistent (virtual-work) load, exact for a point force between nodes in linear beam
theory, where lumping on the chord would miss the end moments.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Beyond this many smoothing widths the smoothed penalty law is exactly zero (it would carry less
# than 1e-13 k g0 there): a point that far needs no exact gap.
CUTOFF_WIDTHS = 30.0
AUX = 8  # per point: ex, ey (chord direction), nx, ny (its left normal), Ln, h, N1, N2


@njit(cache=True)
def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def axis_points(
    X: np.ndarray, u: np.ndarray, elements: np.ndarray, owner: np.ndarray, xi: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points on the deformed axis and their Jacobians.

    Args:
        X: (n, 2) undeformed nodes, mm; u: (n, 3) displacements.
        elements: (k, 2) node ids of the flank elements.
        owner: (p,) element row of each point; xi: (p,) its fraction from node i to node j.
    Returns:
        (p (p, 2) mm, J (p, 2, 6), aux (p, AUX)) with aux for `consistent_loads`.
    """
    n_pts = owner.shape[0]
    p = np.empty((n_pts, 2))
    J = np.empty((n_pts, 2, 6))
    aux = np.empty((n_pts, AUX))
    last = -1
    for q in range(n_pts):
        e = owner[q]
        i, j = elements[e, 0], elements[e, 1]
        if e != last:  # the element's chord and end rotations, once for all its points
            last = e
            x0, y0 = X[j, 0] - X[i, 0], X[j, 1] - X[i, 1]
            L0 = math.hypot(x0, y0)
            ax = x0 + u[j, 0] - u[i, 0]
            ay = y0 + u[j, 1] - u[i, 1]
            Ln = math.hypot(ax, ay)
            ex, ey = ax / Ln, ay / Ln
            nx, ny = -ey, ex
            c0, s0 = x0 / L0, y0 / L0
            alpha = math.atan2(c0 * ey - s0 * ex, c0 * ex + s0 * ey)
            t1, t2 = _wrap(u[i, 2] - alpha), _wrap(u[j, 2] - alpha)
        s = xi[q]
        N1, N2 = s * (1.0 - s) ** 2, -s * s * (1.0 - s)
        h = N1 * t1 + N2 * t2
        # p = x_i + s a + h R a, with R a = (-ay, ax) = Ln n
        p[q, 0] = X[i, 0] + u[i, 0] + s * ax - h * ay
        p[q, 1] = X[i, 1] + u[i, 1] + s * ay + h * ax
        # dp/dx_i = (1 - s) I - h R + (N1 + N2) n n^T ; dp/dx_j = s I + h R - (N1 + N2) n n^T
        g = N1 + N2
        gxx, gxy, gyy = g * nx * nx, g * nx * ny, g * ny * ny
        J[q, 0, 0], J[q, 0, 1], J[q, 1, 0], J[q, 1, 1] = (1.0 - s) + gxx, h + gxy, -h + gxy, (1.0 - s) + gyy
        J[q, 0, 3], J[q, 0, 4], J[q, 1, 3], J[q, 1, 4] = s - gxx, -h - gxy, h - gxy, s - gyy
        J[q, 0, 2], J[q, 1, 2] = N1 * Ln * nx, N1 * Ln * ny
        J[q, 0, 5], J[q, 1, 5] = N2 * Ln * nx, N2 * Ln * ny
        aux[q, 0], aux[q, 1], aux[q, 2], aux[q, 3] = ex, ey, nx, ny
        aux[q, 4], aux[q, 5], aux[q, 6], aux[q, 7] = Ln, h, N1, N2
    return p, J, aux


@njit(cache=True)
def penalty_loads(
    owner: np.ndarray,
    n_elements: int,
    J: np.ndarray,
    aux: np.ndarray,
    gap: np.ndarray,
    normal: np.ndarray,
    turn: np.ndarray,
    k: float,
    g0: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float, float]:
    """Penalty forces at the points and their consistent element loads and tangents.

    Each point carries f = k g0 softplus(-gap / g0) n (see contact.penalty_law), loading the element
    by J^T f; its tangent is J^T K J - d(J^T)/d(dofs) f with K = k_n n n^T - f turn t t^T.

    Args:
        owner: (p,) element row of each point; J, aux: from `axis_points`.
        gap: (p,) surface gaps, mm; normal: (p, 2) outward object normals.
        turn: (p,) rate at which the normal turns as the point slides, 1/mm.
        k: penalty stiffness, N/mm; g0: smoothing width, mm.
    Returns:
        (force (p, 2) on the finger, element_force (k, 6), element_stiffness (k, 6, 6),
        element_coupling (k, 6) = d(residual)/d(delta), closing force N, its slope N/mm).
    """
    n_pts = owner.shape[0]
    force = np.zeros((n_pts, 2))
    ef = np.zeros((n_elements, 6))
    ek = np.zeros((n_elements, 6, 6))
    ec = np.zeros((n_elements, 6))
    total, total_slope = 0.0, 0.0
    kp = np.empty((2, 2))
    va, hrow, H = np.empty(6), np.empty(6), np.empty((6, 6))  # per point, reused
    for q in range(n_pts):
        x = -gap[q] / g0
        if x < -CUTOFF_WIDTHS:
            continue
        pressure = k * g0 * (max(x, 0.0) + math.log1p(math.exp(-abs(x))))
        kn = k * 0.5 * (1.0 + math.tanh(0.5 * x))
        nx, ny = normal[q, 0], normal[q, 1]
        tx, ty = -ny, nx
        slide = pressure * turn[q]
        kp[0, 0] = kn * nx * nx - slide * tx * tx
        kp[0, 1] = kp[1, 0] = kn * nx * ny - slide * tx * ty
        kp[1, 1] = kn * ny * ny - slide * ty * ty
        cx, cy = kp[0, 0], kp[1, 0]  # d(force)/d(delta) enters like a point moving by +e_x
        force[q, 0], force[q, 1] = pressure * nx, pressure * ny
        total -= pressure * nx
        total_slope += kp[0, 0]
        e = owner[q]
        fx, fy = force[q, 0], force[q, 1]
        for a in range(6):
            ef[e, a] += J[q, 0, a] * fx + J[q, 1, a] * fy
            ec[e, a] += J[q, 0, a] * cx + J[q, 1, a] * cy
            kj0 = kp[0, 0] * J[q, 0, a] + kp[0, 1] * J[q, 1, a]
            kj1 = kp[1, 0] * J[q, 0, a] + kp[1, 1] * J[q, 1, a]
            for b in range(6):
                ek[e, b, a] += J[q, 0, b] * kj0 + J[q, 1, b] * kj1
        # Geometric part: the derivative of J^T f with f held fixed.
        ex, ey, nx, ny, Ln = aux[q, 0], aux[q, 1], aux[q, 2], aux[q, 3], aux[q, 4]
        N1, N2 = aux[q, 6], aux[q, 7]
        g = N1 + N2
        rfx, rfy = fy, -fx  # R^T f
        ef_ = ex * fx + ey * fy
        nf = nx * fx + ny * fy
        # d(nu . a-direction) row: nu^T da / Ln, with da = dx_j - dx_i
        va[0], va[1], va[2], va[3], va[4], va[5] = -nx / Ln, -ny / Ln, 0.0, nx / Ln, ny / Ln, 0.0
        for b in range(6):
            hrow[b] = -g * va[b]
        hrow[2] += N1
        hrow[5] += N2
        # d[(nu . f) nu] = -[(e . f) nu + (nu . f) e] (nu^T da) / Ln
        wx, wy = ef_ * nx + nf * ex, ef_ * ny + nf * ey
        H[:] = 0.0
        for b in range(6):
            H[0, b] = -rfx * hrow[b] - g * wx * va[b]
            H[1, b] = -rfy * hrow[b] - g * wy * va[b]
            H[3, b] = rfx * hrow[b] + g * wx * va[b]
            H[4, b] = rfy * hrow[b] + g * wy * va[b]
        # d(F_theta) = N (R^T f) . da
        for c, Nk in ((2, N1), (5, N2)):
            H[c, 0], H[c, 1] = -Nk * rfx, -Nk * rfy
            H[c, 3], H[c, 4] = Nk * rfx, Nk * rfy
        for a in range(6):
            for b in range(6):
                ek[e, a, b] -= H[a, b]
    return force, ef, ek, ec, total, total_slope


@njit(cache=True)
def penetration_fraction(
    elements: np.ndarray,
    owner: np.ndarray,
    J: np.ndarray,
    normal: np.ndarray,
    gap: np.ndarray,
    du: np.ndarray,
    d_delta: float,
    cap: float,
) -> float:
    """Largest fraction (>= 0.05, <= 1) of a step that keeps every point's linearised gap above -cap.

    Args:
        elements: (k, 2) flank elements; owner: (p,) element row of each point; J: (p, 2, 6)
            from `axis_points`; normal: (p, 2) outward object normals; gap: (p,) gaps, mm.
        du: (3 n,) global step of the displacements; d_delta: its step of the closing, mm.
        cap: mm; points already deeper than it are left alone.
    """
    fraction = 1.0
    for q in range(owner.shape[0]):
        e = owner[q]
        i, j = elements[e, 0], elements[e, 1]
        dpx, dpy = 0.0, 0.0
        for a in range(3):
            dpx += J[q, 0, a] * du[3 * i + a] + J[q, 0, 3 + a] * du[3 * j + a]
            dpy += J[q, 1, a] * du[3 * i + a] + J[q, 1, 3 + a] * du[3 * j + a]
        dg = normal[q, 0] * dpx + normal[q, 1] * dpy + normal[q, 0] * d_delta
        room = gap[q] + cap
        if dg < 0.0 and room > 0.0 and gap[q] + dg < -cap:
            fraction = min(fraction, room / -dg)
    return max(0.05, fraction) if fraction < 1.0 else 1.0

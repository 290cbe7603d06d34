"""The loading path under force control: increments with cut-back, the stroke limit and limit points ahead."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._bordered import Point, PressNewton, newton
from .assembly import DOF
from .contact import RigidContact
from .touch import first_touch, penetration_step

__all__ = ["Trace", "limit_estimate", "start_trace"]


def start_trace(solver: PressNewton, contact: RigidContact, first: float, steps: int, max_delta: float) -> Trace:
    """A trace heading for the force `first`, N, in `steps` increments, from a little short of touching.

    `contact` is the real law, whose first touch sets the stroke. The trace starts where the
    smoothed law carries almost nothing: a flat face meeting the flank puts many points at zero gap at once.
    """
    st = solver.st
    touch = first_touch(st, contact)
    zero = np.zeros(DOF * st.n_nodes)
    start = solver.at(zero, touch, 0.0)
    while start.cs.total > 1e-3 * first / steps:
        start = solver.at(zero, start.delta - 2.0 * solver.contact.smoothing, 0.0, near=start)
    return Trace(solver, [start], [0.0], first / steps, touch, max_delta, 0.0)


@dataclass
class Trace:
    """The loading path under force control: converged states and their force levels."""

    solver: PressNewton
    path: list[Point]
    levels: list[float]
    dlevel: float  # the next force increment, N
    touch: float  # delta at first touch, mm
    max_delta: float  # stroke limit after first touch, mm
    tol: float  # residual tolerance along the path, N
    resolution: float = 2e-3  # a limit point closer than this fraction of the goal ends the trace

    def run(self, goal: float, cap: float) -> tuple[str, str, float]:
        """Raise the force from the last level to `goal`: (status, reason, limit force N).

        status "ok", "unreachable" (a limit point or the stroke limit: `limit` is the force
        there) or "failed"; `cap` bounds the penetration of a predicted step, mm.
        """
        solver, path, levels = self.solver, self.path, self.levels
        while levels[-1] < goal * (1 - 1e-12):
            level = levels[-1]
            # Land on the goal itself, not a round-off short of it (the loop's test allows 1e-12).
            target = goal if level + self.dlevel >= goal * (1 - 1e-12) else level + self.dlevel
            last = path[-1]
            u, d = last.u.copy(), last.delta
            if len(path) > 1:
                # Secant predictor along the path: far better than the tangent once the contact
                # zone grows and the force-closing curve stiffens.
                ratio = (target - level) / (level - levels[-2])
                du, dd = ratio * (last.u - path[-2].u), ratio * (last.delta - path[-2].delta)
                s = penetration_step(last.cs, solver.contact, du, dd, cap)
                u, d = u + s * du, d + s * dd
            p, ok, it = newton(solver, solver.at(u, d, target, near=last), target, self.tol, cap)
            peak = limit_estimate(solver, path, levels) if not ok else None
            fold_inside = peak is not None and level <= peak < target  # a fold explains the failure
            if not ok and len(path) > 1 and not fold_inside:
                # Where the flank turns against a pointed object the predictor can land deep in it,
                # and a smaller increment, clipped by the same penetration cap, lands there again:
                # start from the last equilibrium instead before cutting the increment (unless a
                # fold inside the increment explains the failure).
                p, ok, it = newton(
                    solver, solver.at(last.u.copy(), last.delta, target, near=last), target, self.tol, cap
                )
            if ok:
                path.append(p)
                levels.append(target)
                if p.delta - self.touch > self.max_delta:
                    # The force where the stroke ran out, between the last two levels.
                    end = self.touch + self.max_delta
                    w = (end - path[-2].delta) / max(p.delta - path[-2].delta, 1e-300)
                    limit = levels[-2] + min(max(w, 0.0), 1.0) * (target - levels[-2])
                    return (
                        "unreachable",
                        f"stroke limit: delta = {p.delta - self.touch:.3g} mm > {self.max_delta:.3g} mm at F = "
                        f"{target:.3g} N",
                        limit,
                    )
                if it <= 5:
                    self.dlevel *= 1.5
                continue
            self.dlevel /= 2.0
            if fold_inside:
                # A fold lies inside the failed increment: close in on it by halves of what is left
                # rather than by blind halvings, and stop once that is within the resolution.
                if peak - level <= self.resolution * goal:
                    return "unreachable", f"limit point: the closing force peaks near {peak:.3g} N", peak
                self.dlevel = min(self.dlevel, 0.5 * (peak - level))
            if self.dlevel >= solver.opts.min_fraction * goal:
                continue
            if peak is not None and peak < goal:
                return "unreachable", f"limit point: the closing force peaks near {peak:.3g} N", max(peak, level)
            return "failed", f"Newton did not converge beyond F = {level:.3g} N", level
        return "ok", "", levels[-1]

    def reach(self, goal: float, path_tol: float) -> tuple[str, str, float]:
        """`run` to `goal`, N, at the path tolerance for it (path_tol relative, never below Newton's own)."""
        self.tol = max(path_tol * goal, self.solver.opts.tol * goal, self.solver.st.force_floor)
        return self.run(goal, 2.0 * goal / self.solver.contact.penalty)

    def through(self, levels: np.ndarray, path_tol: float) -> tuple[list[tuple[int, str, str]], str, float]:
        """Raise the force through each of `levels` (ascending, N) until one is not reached.

        Returns, per level, (path index of its state, status, reason), and the status and limit force
        (as `run`) of the last level tried; the levels above it keep its state and status.
        """
        status, reason, limit = "ok", "", math.nan
        reached: list[tuple[int, str, str]] = []
        for level in levels:
            if status == "ok":
                status, reason, limit = self.reach(float(level), path_tol)
            reached.append((len(self.path) - 1, status, reason))
        return reached, status, limit

    def capacity(
        self, status: str, limit: float, top: float, probe: float | None, path_tol: float
    ) -> tuple[float, bool]:
        """(capacity N, exact) once the levels up to `top`, N, ended in `status` with `limit` (as `through`).

        The limit point or stroke limit met is the capacity; else the trace goes on to `probe` when it
        is above `top`, and the highest force reached bounds the capacity from below.
        """
        if status == "unreachable":
            return limit, True
        if status == "ok" and probe is not None and probe > top:
            p_status, _, p_limit = self.reach(probe, path_tol)
            return (p_limit, True) if p_status == "unreachable" else (self.levels[-1], False)
        return self.levels[-1], False


def limit_estimate(solver: PressNewton, path: list[Point], levels: list[float]) -> float | None:
    """Force at the limit point ahead, from the closing stiffness of the last equilibria.

    Near a fold the stiffness k = dF/d(delta) vanishes like sqrt(F_max - F), so k^2 is linear in
    F: the last two states give F_max when k falls between them. The contact zone grows by whole
    points, which makes k jitter close to the fold; when the last two do not fall, a least-squares
    line through the last four does, or, failing that, k below half its peak along the path says
    the closing curve has flattened into the fold at the last level. None when k is not falling.
    """
    if len(path) < 3:
        return None
    stiffness = np.array([solver.closing_stiffness(p) for p in path[1:]])
    force = np.asarray(levels[1:], dtype=float)
    (f1, f2), (k1, k2) = force[-2:], stiffness[-2:]
    if k2 <= 0:
        return float(f2)
    if k1 > k2:
        return float(f2 + k2**2 * (f2 - f1) / (k1**2 - k2**2))
    slope, intercept = np.polyfit(force[-4:], stiffness[-4:] ** 2, 1) if np.ptp(force[-4:]) > 0 else (0.0, 0.0)
    if slope < 0:
        return max(float(-intercept / slope), float(f2))
    if k2 < 0.5 * float(np.max(stiffness)):
        return float(f2)
    return None

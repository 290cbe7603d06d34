"""The loading path under force control: increments with cut-back, the stroke limit and limit points ahead."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._bordered import Point, PressNewton, newton
from ._fold import closing_peak, limit_estimate
from .assembly import DOF
from .contact import ContactState, RigidContact
from .touch import penetration_step, touching

__all__ = ["Trace", "start_trace"]

NEAR_TOP, MAX_SEARCHES = 0.1, 3  # the top is sought with delta held from within 10% of it, thrice a trace at most
LINEAR_SHARE = 0.3  # of the linear point-load response that starts the first increment (Trace._first_guess)


def start_trace(solver: PressNewton, contact: RigidContact, first: float, steps: int, max_delta: float) -> Trace:
    """A trace heading for the force `first`, N, in `steps` increments, from a little short of touching.

    `contact` is the real law, whose first touch sets the stroke. The trace starts where the
    smoothed law carries almost nothing: a flat face meeting the flank puts many points at zero gap at once.
    """
    st = solver.st
    touch, seed = touching(st, contact)
    zero = np.zeros(DOF * st.n_nodes)
    start = solver.at(zero, touch, 0.0, seed=seed)
    threshold = 1e-3 * first / steps
    while start.cs.total > threshold:
        start = solver.at(zero, start.delta - _standoff(start.cs, solver.contact, threshold), 0.0, near=start)
    return Trace(solver, [start], [0.0], first / steps, touch, max_delta, 0.0)


def _standoff(cs: ContactState, contact: RigidContact, threshold: float) -> float:
    """How far (mm) to back the undeformed finger off for the smoothed law to carry about threshold / 2, N.

    Backing off by s opens a point's gap by about s |n_x|, and the smoothed force at a gap g is
    below k g0 exp(-g / g0): the s that brings that bound's sum to threshold / 2 is one step,
    where steps of a fixed 2 g0 took half a dozen evaluations.
    """
    k, g0 = contact.penalty, contact.smoothing
    near = cs.gap < 40.0 * g0
    nx = np.maximum(np.abs(cs.normal[near, 0]), 0.1)
    exponents = np.log(k * g0 * nx) - cs.gap[near] / g0
    top = float(np.max(exponents))
    bound = top + math.log(float(np.sum(np.exp(exponents - top))))  # log of the summed bound
    return max(2.0 * g0, g0 * (bound - math.log(0.5 * threshold)) / float(np.min(nx)))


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
    dip: float = -math.inf  # N, the last level from which an increment converged across a fold
    top: tuple[float, str] | None = None  # the closing curve's top ahead (N, why), once found with delta held
    searches: int = 0  # searches for the top with delta held so far (MAX_SEARCHES at most)

    def _near_top(self, level: float, peak: float) -> bool:
        """Whether to search for the curve's top with delta held, from `level` with the top estimated at `peak`, N."""
        return self.top is None and self.searches < MAX_SEARCHES and peak - level <= NEAR_TOP * level

    def _seek_top(self, peak: float, goal: float, cap: float) -> tuple[str, str, float] | None:
        """Seek the curve's top, estimated at `peak` N, with delta held: the outcome when it lies below `goal`, N."""
        self.searches += 1
        self.top, rising = closing_peak(
            self.solver, self.path[-1], peak, self.resolution * min(goal, peak), self.tol, cap,
            self.touch + self.max_delta,
        )  # fmt: skip
        if (beyond := self._beyond_top(goal)) is not None:
            return beyond
        # No top, but the curve rose smoothly with delta held: go on from the states it passed
        # below the goal (a wavy stretch where increments under force control keep failing).
        for p in rising:
            if not self.levels[-1] < float(p.cs.total) < goal:
                break
            self.path.append(p)
            self.levels.append(float(p.cs.total))
        return None

    def _beyond_top(self, goal: float) -> tuple[str, str, float] | None:
        """The "unreachable" outcome once a top found with delta held lies below `goal`, N."""
        if self.top is not None and goal > self.top[0]:
            return "unreachable", self.top[1], self.top[0]
        return None

    def run(self, goal: float, cap: float) -> tuple[str, str, float]:
        """Raise the force from the last level to `goal`: (status, reason, limit force N).

        status "ok", "unreachable" (a limit point or the stroke limit: `limit` is the force
        there) or "failed"; `cap` bounds the penetration of a predicted step, mm.
        """
        path, levels = self.path, self.levels
        if (beyond := self._beyond_top(goal)) is not None:
            return beyond
        while levels[-1] < goal * (1 - 1e-12):
            level = levels[-1]
            # Land on the goal itself, not a round-off short of it (the loop's test allows 1e-12).
            target = goal if level + self.dlevel >= goal * (1 - 1e-12) else level + self.dlevel
            ahead = limit_estimate(self.solver, path, levels)
            if ahead is not None and level <= ahead < target and self._near_top(level, ahead):
                # The path's own stiffness puts the top inside this increment, close by: an
                # increment into it would fail (11-15 evaluations), so seek it with delta held.
                ended = self._seek_top(ahead, goal, cap)
                if ended is not None:
                    return ended
            p, ok, it, peak = self._increment(target, cap)
            if ok:
                path.append(p)
                levels.append(target)
                if p.delta - self.touch > self.max_delta:
                    return self._stroke_limit()
                if it <= 5:
                    self.dlevel *= 1.5
                continue
            if peak is not None and level <= peak < target and self._near_top(level, peak):
                ended = self._seek_top(peak, goal, cap)
                if ended is not None:
                    return ended
            if self.top is not None and self.top[0] >= target:
                peak = None  # the curve's top lies past this increment: it failed on its own
            ended = self._cut_back(level, target, goal, peak)
            if ended is not None:
                return ended
        return "ok", "", levels[-1]

    def _increment(self, target: float, cap: float) -> tuple[Point, bool, int, float | None]:
        """Newton for the force `target`, N, from the last equilibrium: (state, ok, iterations, peak).

        `peak` is the limit point ahead (N) when the first try failed and one is in sight (at
        least the last level when the try converged across a fold).
        """
        solver, path, last, level = self.solver, self.path, self.path[-1], self.levels[-1]
        u, d = last.u.copy(), last.delta
        repeats = True  # whether a Newton from the last equilibrium would take the predictor's first step
        if len(path) > 1:
            # Tangent predictor: the Newton step of the last equilibrium towards the new target
            # (one solve, no evaluation). Over the dataset's box it saves 7% of the evaluations of
            # a secant through the last two equilibria.
            found = solver.direction(last, target)
            if found is not None:
                du, dd, _ = found
                s = penetration_step(last.cs, solver.contact, du, dd, cap)
                u, d = u + s * du, d + s * dd
                repeats = solver.st.limit_step(du, solver.opts) >= s
        else:
            u, d = self._first_guess(target)  # from the start, where the force is nil, the tangent is no guide
        p, ok, it = newton(solver, solver.at(u, d, target, near=last), target, self.tol, cap)
        jumped = ok and not self._continuous(p, target)
        ok = ok and not jumped
        peak = limit_estimate(solver, path, self.levels) if not ok else None
        if jumped:
            self.dip = level
            if peak is None:
                peak = level  # a fold lies inside the increment, its top not in sight: close in on it
        if not ok and len(path) > 1 and not repeats and not (peak is not None and level <= peak < target):
            # Where the flank turns against a pointed object the predictor can land deep in it,
            # and a smaller increment, clipped by the same penetration cap, lands there again:
            # start from the last equilibrium instead before cutting the increment (unless a
            # fold inside the increment explains the failure). Only where Newton's own first
            # step from there is shorter than the predictor's (the rotation limit): else it
            # would step onto the same state and fail again (10% of a trace's evaluations went on
            # such repeats, over 32 dataset cases).
            p, ok, it = newton(solver, solver.at(last.u.copy(), last.delta, target, near=last), target, self.tol, cap)
            ok = ok and self._continuous(p, target)
        return p, ok, it, peak

    def _first_guess(self, target: float) -> tuple[np.ndarray, float]:
        """A start for the first increment, to `target` N from the start: (u (3 n,), delta mm).

        The undeformed finger's linear response to `target` pushed at its touching point, along
        the object's normal there, taken at LINEAR_SHARE of its size: a point load overstates
        how far the flank gives, since the contact spreads as it wraps (over the dataset's box,
        shares 0.25-0.35 start the first Newton closest; 0.3 takes 30 evaluations per one-force
        case in the median against 36 from the start itself).
        """
        solver, start = self.solver, self.path[0]
        st, cs = solver.st, start.cs
        i = int(np.argmin(cs.gap))
        normal = cs.normal[i]
        nx = max(abs(float(normal[0])), 0.1)  # the closing force is the load's x-component
        dofs = st.asm.element_dofs[solver.contact.element_ids[solver.contact.owner[i]]]
        load = np.zeros(DOF * st.n_nodes)
        load[dofs] = cs.jacobian[i].T @ (target * normal / nx)
        du = st.asm.to_global(st.asm.solve(start.band, st.asm.to_equations(load)))
        # The object follows the touching point as it gives, closing the gap it had too.
        dd = (float(normal @ (cs.jacobian[i] @ du[dofs])) + float(cs.gap[i])) / nx
        return start.u + LINEAR_SHARE * du, start.delta + LINEAR_SHARE * dd

    def _continuous(self, p: Point, target: float) -> bool:
        """Whether the equilibrium p at `target`, N, continues the path rather than lying past a fold.

        Newton can converge across a limit point onto a branch that stiffens again (the flank
        wrapping on): the force then rose by far less per mm of closing than the stiffness at
        either end says. Between two states on one smooth branch the secant slope lies between
        their stiffnesses; well below the smaller one (0.8 of it), a dip (a fold) lies between them.
        """
        rise_force = target - self.levels[-1]
        if len(self.path) < 2 or rise_force <= 4.0 * self.solver.opts.min_fraction * target:
            # Close to the smallest increment a dip is no fold worth resolving (a fold that low
            # ends the trace anyway): contact points entering, or sliding past a pointed object's
            # tip, make the stiffness jitter at that scale, and refusing would fail the trace.
            return True
        last = self.path[-1]
        rise = p.delta - last.delta
        stiffness = min(self.solver.closing_stiffness(last), self.solver.closing_stiffness(p))
        return rise > 0 and rise_force / rise >= 0.8 * stiffness

    def _stroke_limit(self) -> tuple[str, str, float]:
        """The "unreachable" outcome once the last state has closed past the stroke limit."""
        path, levels = self.path, self.levels
        # The force where the stroke ran out, between the last two levels: the cubic through both
        # with their closing stiffnesses as slopes (a straight line between increments of a
        # newton or more is a percent or two off).
        (a, b), (f1, f2) = path[-2:], levels[-2:]
        span = max(b.delta - a.delta, 1e-300)
        t = min(max((self.touch + self.max_delta - a.delta) / span, 0.0), 1.0)
        k1, k2 = (self.solver.closing_stiffness(p) * span for p in (a, b))
        cubic = (2 * t**3 - 3 * t**2 + 1) * f1 + (t**3 - 2 * t**2 + t) * k1 + (3 * t**2 - 2 * t**3) * f2
        limit = min(max(cubic + (t**3 - t**2) * k2, f1), f2)
        reason = (
            f"stroke limit: delta = {path[-1].delta - self.touch:.3g} mm > {self.max_delta:.3g} mm at F = "
            f"{levels[-1]:.3g} N"
        )
        return "unreachable", reason, limit

    def _cut_back(self, level: float, target: float, goal: float, peak: float | None) -> tuple[str, str, float] | None:
        """Shrink the increment after a failed one from `level` to `target`, N; the outcome when the trace ends."""
        # Half the span that failed: an increment clipped to land on the goal spans less than
        # dlevel, and halving dlevel alone would try the same increment again (and fail again:
        # the same start, the same target): 6.6% of the evaluations over 64 dataset cases.
        self.dlevel = min(self.dlevel, target - level) / 2.0
        if peak is not None and level <= peak < target:
            # A fold lies inside the failed increment: close in on it by halves of what is left
            # rather than by blind halvings, and stop once an increment within the resolution
            # past the last level fails (the extrapolated peak alone can lie a percent short).
            step = self.resolution * min(goal, peak)
            if peak - level <= step and target - level <= 2.0 * step:
                return "unreachable", f"limit point: the closing force peaks near {peak:.3g} N", peak
            self.dlevel = min(self.dlevel, max(0.5 * (peak - level), step))
        # The smallest increment is a fraction of where the trace heads: the goal, or the limit
        # point ahead when one is in sight (a goal far beyond it would stop the approach early,
        # on an extrapolated peak a percent or two off).
        heading = goal if peak is None else min(goal, max(peak, level))
        if self.dlevel >= self.solver.opts.min_fraction * heading:
            return None
        if peak is not None and peak < goal:
            return "unreachable", f"limit point: the closing force peaks near {peak:.3g} N", max(peak, level)
        if self.dip >= (1.0 - 0.05) * level:
            # Newton fails on the smallest increment just past folds that it converged across:
            # the flank snaps through (sliding past a pointed tip), the force tops out here.
            return "unreachable", f"limit point: the flank snaps through near {level:.3g} N", level
        return "failed", f"Newton did not converge beyond F = {level:.3g} N", level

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

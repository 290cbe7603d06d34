"""Force-controlled closing of the gripper base against a rigid object, through many forces at once.

`press_forces` closes the base until the closing force on the object reaches each of a list of
forces in turn: the base displacement delta is an unknown of a bordered Newton system whose extra
equation is F_contact(u, delta) = F_level, stepped over force levels with adaptive cut-back and
landing exactly on every requested force. One trace gives the state at every force below the
finger's capacity, and (past the top force, up to a probe force) the capacity itself. `press` is
the same for one force. Everything is in the finger frame (base fixed, object moving).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace

import numpy as np

from ._hermite import penetration_fraction
from .assembly import DOF
from .beam import ElementState
from .contact import ContactState, RigidContact
from .solver import NewtonOptions, Structure

log = logging.getLogger(__name__)

__all__ = ["PressResult", "PressTrace", "press", "press_forces", "first_touch"]


@dataclass(frozen=True)
class PressResult:
    """A force-controlled closing against a rigid object.

    Attributes:
        status: "ok", "unreachable" (limit point or stroke limit) or "failed".
        reason: why, when not ok.
        displacements: (n, 3) in the finger frame at the last converged state.
        delta: base displacement along +x, mm.
        contact: ContactState at the last converged state.
        reactions: (n, 3) base reactions, zero on free nodes.
        stress: (m,) peak fibre stress per element, MPa.
        iterations: Newton iterations in total.
        force_reached: closing force at the last converged state, N.
        history: [(delta mm, force N)] at converged increments.
        capacity: the largest closing force the finger brings to bear on the object, N: the
            force at the limit point or at the stroke limit when one was met (capacity_exact),
            else a lower bound: the highest force reached (the target, or the probe force).
        capacity_exact: whether capacity was measured rather than bounded.
    """

    status: str
    reason: str
    displacements: np.ndarray
    delta: float
    contact: ContactState
    reactions: np.ndarray
    stress: np.ndarray
    iterations: int
    force_reached: float
    history: list[tuple[float, float]] = field(default_factory=list)
    capacity: float = math.nan
    capacity_exact: bool = False


def _with_contact(
    st: Structure, es: ElementState, contact: RigidContact, cs: ContactState
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Residual force (3 n,), band matrix and delta-coupling (n_eq,) of elements plus contact."""
    ids = contact.element_ids
    residual = st.internal_force(es) - st.asm.vector(cs.element_force, ids)
    ke = es.stiffness.copy()
    ke[ids] += cs.element_stiffness
    coupling = st.asm.to_equations(st.asm.vector(cs.element_coupling, ids))
    return residual, st.asm.matrix(ke), coupling


def _penetration_step(cs: ContactState, contact: RigidContact, du: np.ndarray, d_delta: float, cap: float) -> float:
    """Step fraction that keeps every node's linearised gap above -cap (mm).

    A full Newton step from a state with few contacts can drive far more surface into the object
    than any final state could hold (one node carrying the whole force penetrates F/k); the huge
    penalty forces that follow throw Newton off. Nodes already deeper than the cap are left alone.
    """
    return penetration_fraction(contact.elements, contact.owner, cs.jacobian, cs.normal, cs.gap, du, d_delta, cap)


def first_touch(st: Structure, contact: RigidContact, max_iter: int = 60) -> float:
    """Closing delta (mm) at which the undeformed finger first touches the object.

    Moving the object by the smallest gap cannot make any point penetrate, so the iteration
    delta += min(gap) approaches the first touch from below.
    """
    u = np.zeros((st.n_nodes, DOF))
    X = st.frame.nodes
    radius = contact.radius[contact.owner]
    delta = 0.0
    found = contact.gaps(X, u, delta)
    gap = found.distance - radius
    if np.min(gap) < 0:
        raise ValueError(f"the object overlaps the undeformed finger by {-np.min(gap):.3g} mm: increase the gap")
    for _ in range(max_iter):
        step = float(np.min(gap))
        if step < 1e-10:
            break
        delta += step
        found = contact.gaps(X, u, delta, near=found)
        gap = found.distance - radius
    return delta


@dataclass
class _Point:
    """One Newton iterate of the bordered system and everything evaluated at it."""

    u: np.ndarray  # (3 n,)
    delta: float
    es: ElementState
    cs: ContactState
    residual: np.ndarray  # (n_eq,) out-of-balance force
    c_res: float  # closing force minus its target, N
    band: np.ndarray
    coupling: np.ndarray  # (n_eq,) d(residual)/d(delta)
    stiffness: float = math.nan  # dF/d(delta) once asked for (at equilibria), N/mm

    def converged(self, tol: float) -> bool:
        return float(np.linalg.norm(self.residual)) <= tol and abs(self.c_res) <= tol


class _Press:
    """Newton on [residual(u, delta) = 0, closing_force(u, delta) = target] for one structure."""

    def __init__(self, st: Structure, contact: RigidContact, opts: NewtonOptions) -> None:
        self.st, self.contact, self.opts = st, contact, opts
        self.evaluations = 0

    def at(self, u: np.ndarray, delta: float, target: float, near: _Point | None = None) -> _Point:
        st, n = self.st, self.st.n_nodes
        self.evaluations += 1
        es = st.elements_at(u.reshape(n, DOF))
        cs = self.contact.state(st.frame.nodes, u.reshape(n, DOF), delta, None if near is None else near.cs)
        f, band, b = _with_contact(st, es, self.contact, cs)
        return _Point(u, delta, es, cs, st.asm.to_equations(f), cs.total - target, band, b)

    def direction(self, p: _Point) -> tuple[np.ndarray, float, float] | None:
        """Newton step (du (3 n,), d_delta) and dF/d(delta) at p, or None when singular."""
        asm = self.st.asm
        y = asm.solve(p.band.copy(), np.column_stack([-p.residual, p.coupling]))
        slope = p.cs.total_slope - float(p.coupling @ y[:, 1])  # dF/d(delta) with equilibrium kept
        if not np.all(np.isfinite(y)) or not slope > 1e-12 * max(p.cs.total_slope, 1e-300):
            return None
        d_delta = (-p.c_res - float(p.coupling @ y[:, 0])) / slope
        return asm.to_global(y[:, 0] - y[:, 1] * d_delta), d_delta, slope

    def step(self, p: _Point, target: float, penetration_cap: float) -> _Point | None:
        """One damped Newton iteration from p.

        The system is the Hessian of the potential U_int + U_contact - target * delta, so the
        directional derivative of that potential along the step, d . [residual, c_res], must
        fall towards zero: when the full step overshoots, a few secant steps on it pull back.
        """
        found = self.direction(p)
        if found is None:
            return None
        du, dd, _ = found
        scale = min(self.st.limit_step(du, self.opts), _penetration_step(p.cs, self.contact, du, dd, penetration_cap))
        free = self.st.asm.free_dofs
        g0 = float(du[free] @ p.residual + dd * p.c_res)
        s = scale
        q = self.at(p.u + s * du, p.delta + s * dd, target, near=p)
        if not g0 < 0:
            return q
        r0 = float(np.linalg.norm(p.residual)) + abs(p.c_res)
        for _ in range(self.opts.line_search):
            g1 = float(du[free] @ q.residual + dd * q.c_res)
            if abs(g1) <= 0.8 * abs(g0) or float(np.linalg.norm(q.residual)) + abs(q.c_res) < 0.5 * r0:
                break
            s_new = s * g0 / (g0 - g1) if g1 != g0 else s
            s_new = min(max(s_new, 0.1 * s), s) if g1 > 0 else min(max(s_new, s), 4 * s, scale)
            if abs(s_new - s) < 1e-3 * s:
                break
            s = s_new
            q = self.at(p.u + s * du, p.delta + s * dd, target, near=p)
        log.debug("  step: cap %.3g, taken %.3g", scale, s)
        return q

    def closing_stiffness(self, p: _Point) -> float:
        """dF/d(delta) at an equilibrium p, N/mm (computed once per point)."""
        if math.isnan(p.stiffness):
            found = self.direction(p)
            p.stiffness = found[2] if found is not None else 0.0
        return p.stiffness


def _newton(solver: _Press, p: _Point, target: float, tol: float, cap: float) -> tuple[_Point, bool, int]:
    """Newton iterations from p until converged, stalled or out of iterations: (point, ok, its)."""
    opts = solver.opts
    best = math.inf
    for it in range(opts.max_iter):
        log.debug("F=%.4g it=%d |R|=%.3e C=%.3e delta=%.5g", target, it, np.linalg.norm(p.residual), p.c_res, p.delta)
        if p.converged(tol):
            return p, True, it
        norm = float(np.linalg.norm(p.residual)) + abs(p.c_res)
        if it >= opts.stall_iter and norm >= best:
            break  # not converging from here: a smaller increment is cheaper than more iterations
        best = min(best, norm)
        q = solver.step(p, target, cap)
        if q is None:
            break
        p = q
    return p, False, opts.max_iter


def press(
    st: Structure,
    contact: RigidContact,
    force: float,
    *,
    steps: int = 3,
    max_delta: float = math.inf,
    options: NewtonOptions | None = None,
    path_smoothing: float = 3.0,
    path_tol: float = 1e-5,
    probe: float | None = None,
) -> PressResult:
    """Close the base along +x until the closing force on the object equals `force`.

    `press_forces` with one force: see there for the arguments. Returns its PressResult, whose
    capacity is the trace's (measured past `force` up to `probe` when that is above it).
    """
    trace = press_forces(
        st,
        contact,
        [force],
        steps=steps,
        max_delta=max_delta,
        options=options,
        path_smoothing=path_smoothing,
        path_tol=path_tol,
        probe=probe,
    )
    return trace.results[0]


@dataclass(frozen=True)
class PressTrace:
    """One closing traced through several forces.

    Attributes:
        results: one PressResult per requested force, in the order asked.
        capacity: the largest closing force the finger brings to bear on the object, N, when
            capacity_exact (a limit point or the stroke limit met below the probe), else a lower
            bound: the highest force reached.
        capacity_exact: whether capacity was measured rather than bounded.
        iterations: Newton evaluations of the whole trace, re-convergence included.
    """

    results: list[PressResult]
    capacity: float
    capacity_exact: bool
    iterations: int


def press_forces(
    st: Structure,
    contact: RigidContact,
    forces: np.ndarray | list[float],
    *,
    steps: int = 3,
    max_delta: float = math.inf,
    options: NewtonOptions | None = None,
    path_smoothing: float = 3.0,
    path_tol: float = 1e-5,
    probe: float | None = None,
) -> PressTrace:
    """Close the base along +x through each of `forces`, N, in one trace.

    The force is raised in increments (grown after easy ones, halved after failed ones) that land
    exactly on every requested force; each starts from a secant extrapolation of the last two
    equilibria. The path only leads to the answers, so it is traced with a contact law
    `path_smoothing` times smoother and a looser tolerance, which spares most Newton iterations;
    the state at each force is then re-converged with the real contact law and tolerance, from
    the path's state there (the path itself goes on undisturbed).

    Args:
        st: the finger structure (clamped at its base).
        contact: the rigid object and the flank elements it can touch (its penalty serves every
            force: set it for the highest).
        forces: (K,) target closing forces, N, each > 0, in any order (repeats allowed).
        steps: the first force is reached in this many increments at first.
        max_delta: stroke limit of the base after first touch, mm; beyond it the force counts
            as unreachable.
        options: Newton controls (tol is the final tolerance, relative to each force).
        path_smoothing: factor >= 1 on the contact smoothing along the path.
        path_tol: residual tolerance along the path, relative to the force being approached.
        probe: when above the highest force, keep closing past it, up to this force, to measure
            the finger's capacity.
    Returns:
        PressTrace. A force past a limit point of the force-closing curve or the stroke limit is
        "unreachable" and one that Newton cannot reach even on the smallest increment "failed";
        either holds the last converged state before it, and so does every higher force.
    """
    opts = options or NewtonOptions()
    requested = np.asarray(forces, dtype=float).reshape(-1)
    if requested.size == 0 or not np.all(np.isfinite(requested)) or np.any(requested <= 0):
        raise ValueError(f"forces = {requested.tolist()}: need one or more finite forces > 0 N")
    levels_asked = np.unique(requested)  # ascending
    n = st.n_nodes
    loose = replace(contact, smoothing=contact.smoothing * path_smoothing) if path_smoothing > 1 else contact
    solver = _Press(st, loose, opts)
    touch = first_touch(st, contact)
    # Start a little short of touching, where the smoothed contact carries almost nothing: a flat
    # face meeting the flank puts many points at zero gap at once.
    first = float(levels_asked[0])
    zero = np.zeros(DOF * n)
    start = solver.at(zero, touch, 0.0)
    while start.cs.total > 1e-3 * first / steps:
        start = solver.at(zero, start.delta - 2.0 * loose.smoothing, 0.0, near=start)

    trace = _Trace(solver, [start], [0.0], first / steps, touch, max_delta, 0.0)
    status, reason, limit = "ok", "", math.nan
    reached: list[tuple[int, str, str]] = []  # per ascending force: (path index, status, reason)
    for level in levels_asked:
        if status == "ok":
            trace.tol = max(path_tol * level, opts.tol * level, st.force_floor)
            status, reason, limit = trace.run(float(level), 2.0 * level / contact.penalty)
        reached.append((len(trace.path) - 1, status, reason))
    top = float(levels_asked[-1])
    if status == "unreachable":
        capacity, exact = limit, True
    else:
        capacity, exact = trace.levels[-1], False
        if status == "ok" and probe is not None and probe > top:
            trace.tol = max(path_tol * probe, opts.tol * probe, st.force_floor)
            p_status, _, p_limit = trace.run(probe, 2.0 * probe / contact.penalty)
            capacity, exact = (p_limit, True) if p_status == "unreachable" else (trace.levels[-1], False)

    evaluations = solver.evaluations
    by_level: dict[float, PressResult] = {}
    for level, (index, level_status, level_reason) in zip(levels_asked, reached):
        final = trace.path[index]
        if level_status == "ok" and loose is not contact:
            final, spent = _reconverge(st, contact, opts, final, trace.levels[index], path_smoothing)
            evaluations += spent
            if final is None:
                # Rare: trace this force again with the real law all the way.
                again = press_forces(
                    st,
                    contact,
                    [level],
                    steps=steps,
                    max_delta=max_delta,
                    options=opts,
                    path_smoothing=1.0,
                    path_tol=path_tol,
                )
                evaluations += again.iterations
                by_level[float(level)] = again.results[0]
                if again.capacity_exact and (not exact or again.capacity < capacity):
                    # The smoother path passed a force that the real law cannot reach: the real
                    # law's limit is the capacity.
                    capacity, exact = again.capacity, True
                continue
        by_level[float(level)] = _result(
            st,
            contact,
            final,
            level_status,
            level_reason,
            trace.path[: index + 1],
            trace.levels[: index + 1],
            capacity,
            exact,
        )
    results = [
        replace(by_level[float(f)], iterations=evaluations, capacity=float(capacity), capacity_exact=bool(exact))
        for f in requested
    ]
    return PressTrace(results, float(capacity), bool(exact), evaluations)


def _reconverge(
    st: Structure, contact: RigidContact, opts: NewtonOptions, p: _Point, level: float, path_smoothing: float
) -> tuple[_Point | None, int]:
    """The path's state p at `level` re-converged with the real contact law: (point or None, evaluations).

    The smoothing is tightened in steps of sqrt(10), so that each start lies inside Newton's reach.
    """
    tol = max(opts.tol * level, st.force_floor)
    cap = 2.0 * level / contact.penalty
    factor, evaluations = path_smoothing, 0
    while factor > 1.0:
        factor = max(1.0, factor / math.sqrt(10.0))
        tighter = replace(contact, smoothing=contact.smoothing * factor)
        tight = _Press(st, tighter, opts)
        d = p.delta + _standoff_shift(p.cs, tighter)
        p, ok, _ = _newton(tight, tight.at(p.u, d, level, near=p), level, tol, cap)
        evaluations += tight.evaluations
        if not ok:
            return None, evaluations
    return p, evaluations


def _result(
    st: Structure,
    contact: RigidContact,
    final: _Point,
    status: str,
    reason: str,
    path: list[_Point],
    levels: list[float],
    capacity: float,
    exact: bool,
) -> PressResult:
    n = st.n_nodes
    fint = st.internal_force(final.es).reshape(n, DOF)
    fc = st.asm.vector(final.cs.element_force, contact.element_ids).reshape(n, DOF)
    reactions = np.zeros((n, DOF))
    reactions[st.fixed] = fint[st.fixed] - fc[st.fixed]
    return PressResult(
        status=status,
        reason=reason,
        displacements=final.u.reshape(n, DOF),
        delta=final.delta,
        contact=final.cs,
        reactions=reactions,
        stress=st.stress(final.es),
        iterations=0,
        force_reached=final.cs.total,
        history=[(q.delta, lv) for q, lv in zip(path, levels)],
        capacity=float(capacity),
        capacity_exact=bool(exact),
    )


@dataclass
class _Trace:
    """The loading path under force control: converged states and their force levels."""

    solver: _Press
    path: list[_Point]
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
                s = _penetration_step(last.cs, solver.contact, du, dd, cap)
                u, d = u + s * du, d + s * dd
            p, ok, it = _newton(solver, solver.at(u, d, target, near=last), target, self.tol, cap)
            peak = _limit_estimate(solver, path, levels) if not ok else None
            fold_inside = peak is not None and level <= peak < target  # a fold explains the failure
            if not ok and len(path) > 1 and not fold_inside:
                # Where the flank turns against a pointed object the predictor can land deep in it,
                # and a smaller increment, clipped by the same penetration cap, lands there again:
                # start from the last equilibrium instead before cutting the increment (unless a
                # fold inside the increment explains the failure).
                p, ok, it = _newton(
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


def _standoff_shift(cs: ContactState, tighter: RigidContact) -> float:
    """Closing (mm) that keeps the contact forces of `cs` under a tighter smoothed law.

    A smoothed penalty carries a point's force f at the gap g = -g0 softplus^-1(f / (k g0)); a
    smaller g0 wants the surface closer, by the force-weighted mean of the change in gap.
    """
    f = np.hypot(cs.force[:, 0], cs.force[:, 1])
    loaded = f > 1e-12 * max(float(f.sum()), 1e-300)
    if not np.any(loaded):
        return 0.0
    k, g0 = tighter.penalty, tighter.smoothing
    y = f[loaded] / (k * g0)
    x = np.where(y > 30.0, y, np.log(np.expm1(np.minimum(y, 30.0))))  # softplus^-1, overflow-free
    change = cs.gap[loaded] - (-g0 * x)
    nx = np.maximum(np.abs(cs.normal[loaded, 0]), 0.1)
    return float(np.sum(f[loaded] * change / nx) / np.sum(f[loaded]))


def _limit_estimate(solver: _Press, path: list[_Point], levels: list[float]) -> float | None:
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

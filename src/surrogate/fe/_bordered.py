"""Newton on the bordered system of a force-controlled closing: equilibrium in u plus the closing force in delta."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

from ..objects import ContourDistance
from .assembly import DOF
from .beam import ElementState
from .contact import ContactState, RigidContact
from .solver import NewtonOptions, Structure
from .touch import penetration_step

log = logging.getLogger(__name__)

__all__ = ["Point", "PressNewton", "newton"]


@dataclass
class Point:
    """One Newton iterate of the bordered system and everything evaluated at it."""

    u: np.ndarray  # (3 n,)
    delta: float
    es: ElementState
    cs: ContactState
    residual: np.ndarray  # (n_eq,) out-of-balance force
    c_res: float  # closing force minus its target, N
    band: np.ndarray
    coupling: np.ndarray  # (n_eq,) d(residual)/d(delta)
    # (K^-1 [-residual, coupling] (n_eq, 2), dF/d(delta)) once solved; () where K was singular
    solved: tuple[np.ndarray, float] | tuple[()] | None = None
    residual_norm: float = field(init=False)  # |residual|, N: Newton reads it three or four times an iterate

    def __post_init__(self) -> None:
        self.residual_norm = math.sqrt(float(self.residual @ self.residual))  # np.linalg.norm's sum, no checks

    def converged(self, tol: float) -> bool:
        return self.residual_norm <= tol and abs(self.c_res) <= tol


class PressNewton:
    """Newton on [residual(u, delta) = 0, closing_force(u, delta) = target] for one structure."""

    def __init__(self, st: Structure, contact: RigidContact, opts: NewtonOptions) -> None:
        self.st, self.contact, self.opts = st, contact, opts
        self.evaluations = 0

    def at(
        self,
        u: np.ndarray,
        delta: float,
        target: float | None,
        near: Point | None = None,
        seed: ContourDistance | None = None,
    ) -> Point:
        """The state at (u (3 n,), delta mm) for the closing force `target`, N, or with delta held
        where `target` is None (c_res 0); `near` (a nearby state) or `seed` (closest contour points
        of nearby contact points) warm-starts the contact."""
        st, n = self.st, self.st.n_nodes
        self.evaluations += 1
        es = st.elements_at(u.reshape(n, DOF))
        cs = self.contact.state(st.frame.nodes, u.reshape(n, DOF), delta, None if near is None else near.cs, seed)
        extra = (cs.element_stiffness, cs.element_force, cs.element_coupling)
        residual, band, coupling = st.asm.system(es.stiffness, es.force, self.contact.element_ids, extra)
        c_res = 0.0 if target is None else cs.total - target
        return Point(u, delta, es, cs, residual, c_res, band, coupling)

    def direction(
        self, p: Point, target: float | None = None, held: bool = False
    ) -> tuple[np.ndarray, float, float] | None:
        """Newton step (du (3 n,), d_delta) and dF/d(delta) at p, or None when singular.

        `target`, N, replaces the force p was evaluated for: at an equilibrium that step is the
        tangent towards the new force. `held`: the step with delta held (d_delta 0), which needs
        K regular only, not the closing to stiffen. The solve is kept on p, so asking again costs
        no solve.
        """
        found = self._solved(p)
        if found is None:
            return None
        y, slope = found
        if held:
            return self.st.asm.to_global(y[:, 0]), 0.0, slope
        if not self._stiffens(p, slope):
            return None
        c_res = p.c_res if target is None else p.cs.total - target
        d_delta = (-c_res - float(p.coupling @ y[:, 0])) / slope
        return self.st.asm.to_global(y[:, 0] - y[:, 1] * d_delta), d_delta, slope

    def _solved(self, p: Point) -> tuple[np.ndarray, float] | None:
        """(K^-1 [-residual, coupling] (n_eq, 2), dF/d(delta) with equilibrium kept) at p, solved once.

        None when K is singular.
        """
        if p.solved is None:
            y = self.st.asm.solve(p.band, np.column_stack([-p.residual, p.coupling]))
            slope = p.cs.total_slope - float(p.coupling @ y[:, 1])
            # A NaN or infinity anywhere makes the sum one too: a check in one pass, not an array of flags.
            p.solved = (y, slope) if math.isfinite(float(y.sum()) + slope) else ()
        return p.solved or None

    @staticmethod
    def _stiffens(p: Point, slope: float) -> bool:
        """Whether the closing force rises with delta at p (slope dF/d(delta), N/mm) beyond round-off."""
        return slope > 1e-12 * max(p.cs.total_slope, 1e-300)

    def step(self, p: Point, target: float | None, penetration_cap: float) -> Point | None:
        """One damped Newton iteration from p (delta held where `target` is None).

        The system is the Hessian of the potential U_int + U_contact - target * delta, so the
        directional derivative of that potential along the step, d . [residual, c_res], must
        fall towards zero: when the full step overshoots, a few secant steps on it pull back.
        """
        found = self.direction(p, held=target is None)
        if found is None:
            return None
        du, dd, _ = found
        scale = min(self.st.limit_step(du, self.opts), penetration_step(p.cs, self.contact, du, dd, penetration_cap))
        free = self.st.asm.free_dofs
        g0 = float(du[free] @ p.residual + dd * p.c_res)
        s = scale
        q = self.at(p.u + s * du, p.delta + s * dd, target, near=p)
        if not g0 < 0:
            return q
        r0 = p.residual_norm + abs(p.c_res)
        for _ in range(self.opts.line_search):
            g1 = float(du[free] @ q.residual + dd * q.c_res)
            if abs(g1) <= 0.8 * abs(g0) or q.residual_norm + abs(q.c_res) < 0.5 * r0:
                break
            s_new = s * g0 / (g0 - g1) if g1 != g0 else s
            s_new = min(max(s_new, 0.1 * s), s) if g1 > 0 else min(max(s_new, s), 4 * s, scale)
            if abs(s_new - s) < 1e-3 * s:
                break
            s = s_new
            q = self.at(p.u + s * du, p.delta + s * dd, target, near=p)
        log.debug("  step: cap %.3g, taken %.3g", scale, s)
        return q

    def closing_stiffness(self, p: Point) -> float:
        """dF/d(delta) at an equilibrium p, N/mm (0 where singular or where the closing softens; the
        solve is p's own, done once)."""
        found = self._solved(p)
        return found[1] if found is not None and self._stiffens(p, found[1]) else 0.0

    def closing_tangent(self, p: Point) -> np.ndarray | None:
        """du/d(delta) (3 n,) along the equilibria through p (-K^-1 coupling); None where K is singular."""
        found = self._solved(p)
        return None if found is None else -self.st.asm.to_global(found[0][:, 1])

    def closing_slope(self, p: Point) -> float | None:
        """dF/d(delta) at an equilibrium p, N/mm, of either sign (negative past a top); None where K is singular."""
        found = self._solved(p)
        return None if found is None else found[1]


def newton(solver: PressNewton, p: Point, target: float | None, tol: float, cap: float) -> tuple[Point, bool, int]:
    """Newton iterations from p until converged, stalled or out of iterations: (point, ok, its).

    `target` None holds delta (p's own).
    """
    opts = solver.opts
    norms: list[float] = []
    for it in range(opts.max_iter):
        log.debug("F=%s it=%d |R|=%.3e C=%.3e delta=%.5g", target, it, p.residual_norm, p.c_res, p.delta)
        if p.converged(tol):
            return p, True, it
        norms.append(p.residual_norm + abs(p.c_res))
        if it >= opts.stall_iter and norms[-1] >= 0.5 * norms[-4]:
            # Not converging from here (the residual did not halve over the last three
            # iterations): a smaller increment is cheaper than more iterations. Not the start's
            # residual as the mark: from a state with no contact the first steps drive the flank
            # into the object, and the residual climbs by orders before it converges.
            break
        q = solver.step(p, target, cap)
        if q is None:
            break
        p = q
    return p, False, opts.max_iter

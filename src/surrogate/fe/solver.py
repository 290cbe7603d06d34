"""Newton-Raphson for the co-rotational frame: dead loads, and force-controlled contact closing.

`solve_frame` applies nodal dead loads proportionally. `press` closes the gripper base against a
rigid object until the closing force reaches a target: the base displacement delta is an unknown
of a bordered Newton system whose extra equation is F_contact(u, delta) = F_level, stepped over
force levels with adaptive cut-back. Everything is in the finger frame (base fixed, object moving).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

from ..geometry import Frame
from ..materials import Material
from .assembly import DOF, BandedAssembler
from .beam import ElementState, Sections, element_state, element_stress
from .contact import ContactState, RigidContact

log = logging.getLogger(__name__)

__all__ = ["FrameResult", "PressResult", "NewtonOptions", "Structure", "solve_frame", "press"]


@dataclass(frozen=True)
class NewtonOptions:
    """Solver controls.

    Args:
        tol: residual tolerance relative to the load scale.
        max_iter: Newton iterations per increment before a cut-back.
        min_fraction: smallest increment, as a fraction of the total load, before giving up.
        max_rotation_step: cap on a nodal rotation change in one iteration, rad.
        stall_iter: after this many iterations, cut back as soon as the residual stops falling.
    """

    tol: float = 1e-9
    max_iter: int = 30
    min_fraction: float = 1.0 / 512
    max_rotation_step: float = 0.5
    stall_iter: int = 8


@dataclass(frozen=True)
class FrameResult:
    """Equilibrium of a frame under dead loads.

    Attributes:
        displacements: (n, 3) [ux mm, uy mm, rotation rad].
        reactions: (n, 3) support reactions [N, N, N*mm], zero on free nodes.
        converged: whether the full load was reached.
        iterations: Newton iterations in total.
        stress: (m,) peak fibre stress per element, MPa.
    """

    displacements: np.ndarray
    reactions: np.ndarray
    converged: bool
    iterations: int
    stress: np.ndarray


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


class Structure:
    """A frame and its material, ready for repeated Newton solves.

    Args:
        frame: the beam frame.
        material: its elastic material.
        fixed: ids of clamped nodes (all three dofs held at zero); frame.base when None.
    """

    def __init__(self, frame: Frame, material: Material, fixed: np.ndarray | None = None) -> None:
        self.frame = frame
        self.material = material
        self.fixed = np.asarray(frame.base if fixed is None else fixed, dtype=int).reshape(-1)
        if self.fixed.size == 0:
            raise ValueError("fixed = []: a frame needs at least one clamped node to be stable")
        if self.fixed.min() < 0 or self.fixed.max() >= len(frame.nodes):
            raise ValueError(f"fixed refers to node ids outside [0, {len(frame.nodes) - 1}]")
        self.sections = Sections.of(frame.nodes, frame.elements, frame.thickness, frame.depth, material.E)
        self.asm = BandedAssembler(len(frame.nodes), frame.elements, self.fixed)

    @property
    def n_nodes(self) -> int:
        return len(self.frame.nodes)

    def elements_at(self, u: np.ndarray) -> ElementState:
        return element_state(self.frame.nodes, self.frame.elements, self.sections, u)

    def internal_force(self, es: ElementState) -> np.ndarray:
        """(3 n,) global internal force vector."""
        return self.asm.vector(es.force)

    def stress(self, es: ElementState) -> np.ndarray:
        return element_stress(es, self.sections)

    def limit_step(self, du: np.ndarray, opts: NewtonOptions) -> float:
        """Scale factor <= 1 that keeps rotation and displacement changes moderate."""
        rot = np.max(np.abs(du[2::DOF])) if du.size else 0.0
        trans = np.max(np.abs(np.r_[du[0::DOF], du[1::DOF]])) if du.size else 0.0
        size = max(np.ptp(self.frame.nodes[:, 0]), np.ptp(self.frame.nodes[:, 1]))
        scale = 1.0
        if rot > opts.max_rotation_step:
            scale = opts.max_rotation_step / rot
        if trans > 0.25 * size:
            scale = min(scale, 0.25 * size / trans)
        return scale


def solve_frame(
    frame: Frame,
    material: Material,
    loads: np.ndarray,
    *,
    fixed: np.ndarray | None = None,
    steps: int = 10,
    options: NewtonOptions | None = None,
) -> FrameResult:
    """Static equilibrium under proportional nodal dead loads.

    Args:
        frame: the beam frame.
        material: elastic material (E used).
        loads: (n, 3) nodal [Fx N, Fy N, M N*mm], applied in `steps` equal increments (each cut in
            half on non-convergence).
        fixed: clamped node ids; frame.base when None.
        steps: number of load increments, >= 1.
        options: Newton controls.
    Returns:
        FrameResult; converged is False when even the smallest increment failed.
    """
    opts = options or NewtonOptions()
    loads = np.asarray(loads, dtype=float)
    n = len(frame.nodes)
    if loads.shape != (n, DOF):
        raise ValueError(f"loads of shape {loads.shape}: expected ({n}, 3) [Fx, Fy, M] per node")
    if not np.all(np.isfinite(loads)):
        raise ValueError("loads contain NaN or infinite values")
    if not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ValueError(f"steps = {steps!r}: must be an integer >= 1")
    st = Structure(frame, material, fixed)
    asm = st.asm
    f_ext = asm.to_equations(loads.reshape(-1))
    scale = max(float(np.linalg.norm(f_ext)), 1e-12)

    u = np.zeros(DOF * n)
    lam, dlam = 0.0, 1.0 / steps
    iterations = 0
    converged = True
    while lam < 1.0 - 1e-12:
        target = min(1.0, lam + dlam)
        trial = u.copy()
        ok = False
        for it in range(opts.max_iter):
            es = st.elements_at(trial.reshape(n, DOF))
            residual = asm.to_equations(st.internal_force(es)) - target * f_ext
            iterations += 1
            if np.linalg.norm(residual) <= opts.tol * scale:
                ok = True
                break
            du = asm.solve(asm.matrix(es.stiffness), -residual)
            if not np.all(np.isfinite(du)):
                break
            du_global = asm.to_global(du)
            trial += st.limit_step(du_global, opts) * du_global
        if ok:
            u, lam = trial, target
            if it <= 4:
                dlam = min(2.0 * dlam, 1.0)
        else:
            dlam /= 2.0
            if dlam < opts.min_fraction:
                converged = False
                break
    es = st.elements_at(u.reshape(n, DOF))
    fint = st.internal_force(es).reshape(n, DOF)
    reactions = np.zeros((n, DOF))
    reactions[st.fixed] = fint[st.fixed] - lam * loads[st.fixed]
    return FrameResult(u.reshape(n, DOF), reactions, converged, iterations, st.stress(es))


def _penetration_step(cs: ContactState, contact: RigidContact, du: np.ndarray, d_delta: float, cap: float) -> float:
    """Step fraction that keeps every node's linearised gap above -cap (mm).

    A full Newton step from a state with few contacts can drive far more surface into the object
    than any final state could hold (one node carrying the whole force penetrates F/k); the huge
    penalty forces that follow throw Newton off. Nodes already deeper than the cap are left alone.
    """
    ids = contact.nodes
    d_nodes = du.reshape(-1, DOF)[ids]
    # The offset's rotation term is left out: translation and closing dominate the gap change.
    dg = np.einsum("ij,ij->i", cs.normal, d_nodes[:, :2]) + cs.normal[:, 0] * d_delta
    room = cs.gap + cap
    limited = (dg < 0) & (room > 0) & (cs.gap + dg < -cap)
    if not np.any(limited):
        return 1.0
    return float(max(0.05, np.min(room[limited] / -dg[limited])))


def closing_stiffness(st: Structure, contact: RigidContact, u: np.ndarray, delta: float) -> float:
    """dF/d(delta) at an equilibrium state (N/mm): the slope of the force-closing curve.

    It falls to zero at a limit point (collapse, snap-through), past which force control cannot go.
    """
    n = st.n_nodes
    es = st.elements_at(u.reshape(n, DOF))
    cs = contact.state(st.frame.nodes, u.reshape(n, DOF), delta)
    band = st.asm.matrix(es.stiffness, contact.nodes, cs.stiffness)
    coupling = np.zeros((n, DOF))
    np.add.at(coupling, contact.nodes, cs.coupling)
    b = st.asm.to_equations(coupling.reshape(-1))
    y = st.asm.solve(band, b)
    return cs.total_slope - float(b @ y)


def first_touch(st: Structure, contact: RigidContact, max_iter: int = 60) -> tuple[float, int]:
    """Closing delta (mm) at which the undeformed finger first touches the object, and the node.

    Moving the object by the smallest gap cannot make any point penetrate, so the iteration
    delta += min(gap) approaches the first touch from below.
    """
    u = np.zeros((st.n_nodes, DOF))
    points = contact.surface_points(st.frame.nodes, u)
    delta = 0.0
    gap = contact.shape.signed_distance(points - contact.object_centre(delta)).distance
    if np.min(gap) < 0:
        raise ValueError(f"the object overlaps the undeformed finger by {-np.min(gap):.3g} mm: increase the gap")
    for _ in range(max_iter):
        step = float(np.min(gap))
        if step < 1e-10:
            break
        delta += step
        gap = contact.shape.signed_distance(points - contact.object_centre(delta)).distance
    return delta, int(np.argmin(gap))


def press(
    st: Structure,
    contact: RigidContact,
    force: float,
    *,
    steps: int = 3,
    max_delta: float = math.inf,
    options: NewtonOptions | None = None,
) -> PressResult:
    """Close the base along +x until the closing force on the object equals `force`.

    Args:
        st: the finger structure (clamped at its base).
        contact: the rigid object and the contact nodes.
        force: target closing force, N (> 0).
        steps: initial number of force increments (adapted on the way).
        max_delta: stroke limit of the base, mm; beyond it the force counts as unreachable.
        options: Newton controls.
    Returns:
        PressResult; status "unreachable" at a limit point or the stroke limit, "failed" when
        Newton does not converge even on the smallest increment.
    """
    opts = options or NewtonOptions()
    n = st.n_nodes
    asm = st.asm
    X = st.frame.nodes
    delta0, _ = first_touch(st, contact)

    u = np.zeros(DOF * n)
    delta = delta0
    level, dlevel = 0.0, force / steps
    iterations = 0
    history = [(delta0, 0.0)]
    status, reason = "ok", ""
    previous: tuple[np.ndarray, float, float, ContactState] | None = None
    while level < force * (1 - 1e-12):
        target = min(force, level + dlevel)
        trial_u, trial_d = u.copy(), delta
        if previous is not None:
            # Secant predictor along the converged path: far better than the tangent once the
            # contact zone grows and the force-delta curve stiffens.
            u_prev, d_prev, f_prev, cs_prev = previous
            ratio = (target - level) / (level - f_prev)
            du, dd = ratio * (u - u_prev), ratio * (delta - d_prev)
            scale = _penetration_step(cs_prev, contact, du, dd, 2.0 * force / contact.penalty)
            trial_u += scale * du
            trial_d += scale * dd
        ok = False
        best = math.inf
        for it in range(opts.max_iter):
            es = st.elements_at(trial_u.reshape(n, DOF))
            cs = contact.state(X, trial_u.reshape(n, DOF), trial_d)
            f = st.internal_force(es)
            np.add.at(f.reshape(n, DOF), contact.nodes, -cs.nodal)
            residual = asm.to_equations(f)
            c_res = cs.total - target
            iterations += 1
            log.debug("F=%.4g it=%d |R|=%.3e C=%.3e delta=%.5g", target, it, np.linalg.norm(residual), c_res, trial_d)
            norm = float(np.linalg.norm(residual)) + abs(c_res)
            if np.linalg.norm(residual) <= opts.tol * force and abs(c_res) <= opts.tol * force:
                ok = True
                break
            best = min(best, norm)
            if it >= opts.stall_iter and norm > 1e-3 * best ** 0.5 * force ** 0.5 and norm >= best:
                break  # not converging from here: a smaller increment is cheaper than more iterations
            band = asm.matrix(es.stiffness, contact.nodes, cs.stiffness)
            coupling = np.zeros((n, DOF))
            np.add.at(coupling, contact.nodes, cs.coupling)
            b = asm.to_equations(coupling.reshape(-1))
            y = asm.solve(band, np.column_stack([-residual, b]))
            slope = cs.total_slope - float(b @ y[:, 1])  # dF/d(delta) with equilibrium kept
            if not np.all(np.isfinite(y)) or not slope > 1e-12 * cs.total_slope:
                break
            d_delta = (-c_res - float(b @ y[:, 0])) / slope
            du = asm.to_global(y[:, 0] - y[:, 1] * d_delta)
            scale = min(st.limit_step(du, opts), _penetration_step(cs, contact, du, d_delta, 2.0 * force / contact.penalty))
            trial_u += scale * du
            trial_d += scale * d_delta
        if ok:
            previous = (u, delta, level, cs)
            u, delta, level = trial_u, trial_d, target
            history.append((delta, level))
            if delta - delta0 > max_delta:
                status, reason = "unreachable", f"stroke limit: delta = {delta:.3g} mm > {max_delta:.3g} mm at F = {level:.3g} N"
                break
            if it <= 5:
                dlevel *= 1.5
        else:
            dlevel /= 2.0
            if dlevel < opts.min_fraction * force:
                tangent = closing_stiffness(st, contact, u, delta)
                secant = level / max(delta - delta0, 1e-12)
                if not tangent > 0.1 * secant:
                    status, reason = "unreachable", f"limit point: the closing force peaks near {level:.3g} N"
                else:
                    status, reason = "failed", f"Newton did not converge beyond F = {level:.3g} N"
                break
    es = st.elements_at(u.reshape(n, DOF))
    cs = contact.state(X, u.reshape(n, DOF), delta)
    fint = st.internal_force(es).reshape(n, DOF)
    reactions = np.zeros((n, DOF))
    reactions[st.fixed] = fint[st.fixed]
    fc = np.zeros((n, DOF))
    np.add.at(fc, contact.nodes, cs.nodal)
    reactions[st.fixed] -= fc[st.fixed]
    return PressResult(
        status=status,
        reason=reason,
        displacements=u.reshape(n, DOF),
        delta=delta,
        contact=cs,
        reactions=reactions,
        stress=st.stress(es),
        iterations=iterations,
        force_reached=cs.total,
        history=history,
    )

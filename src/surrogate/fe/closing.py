"""Force-controlled closing of the gripper base against a rigid object, through many forces at once.

`press_forces` closes the base until the closing force on the object reaches each of a list of
forces in turn: the base displacement delta is an unknown of a bordered Newton system whose extra
equation is F_contact(u, delta) = F_level, stepped over force levels with adaptive cut-back and
landing exactly on every requested force. One trace gives the state at every force below the
finger's capacity, and (past the top force, up to a probe force) the capacity itself. `press` is
the same for one force. Everything is in the finger frame (base fixed, object moving).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ._bordered import PressNewton
from ._path import Trace, start_trace
from ._reconverge import reconverge
from .contact import RigidContact
from .press_result import PressResult, PressTrace, result_at
from .solver import NewtonOptions, Structure
from .touch import first_touch

__all__ = ["PressResult", "PressTrace", "press", "press_forces", "first_touch"]


def press(
    st: Structure,
    contact: RigidContact,
    force: float,
    *,
    steps: int = 3,
    max_delta: float = math.inf,
    options: NewtonOptions | None = None,
    path_smoothing: float = 3.0,
    path_tol: float = 1e-4,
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
class _Controls:
    """The controls of one press_forces call that a retrace of a single force repeats."""

    steps: int
    max_delta: float  # mm
    options: NewtonOptions
    path_smoothing: float
    path_tol: float


def press_forces(
    st: Structure,
    contact: RigidContact,
    forces: np.ndarray | list[float],
    *,
    steps: int = 3,
    max_delta: float = math.inf,
    options: NewtonOptions | None = None,
    path_smoothing: float = 3.0,
    path_tol: float = 1e-4,
    probe: float | None = None,
) -> PressTrace:
    """Close the base along +x through each of `forces`, N, in one trace.

    The force is raised in increments (grown after easy ones, halved after failed ones) that land
    exactly on every requested force; each starts from the tangent at the last equilibrium. The
    path only leads to the answers, so it is traced with a contact law `path_smoothing` times
    smoother and a looser tolerance, which spares most Newton iterations; the state at each force
    is then re-converged with the real contact law and tolerance, from the path's state there (the
    path itself goes on undisturbed).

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
    loose = replace(contact, smoothing=contact.smoothing * path_smoothing) if path_smoothing > 1 else contact
    trace = start_trace(PressNewton(st, loose, opts), contact, float(levels_asked[0]), steps, max_delta)
    reached, status, limit = trace.through(levels_asked, path_tol)
    capacity, exact = trace.capacity(status, limit, float(levels_asked[-1]), probe, path_tol)
    controls = _Controls(steps, max_delta, opts, path_smoothing, path_tol)
    by_level, evaluations, capacity, exact = _settle(
        st, contact, trace, levels_asked, reached, capacity, exact, controls
    )
    results = [
        replace(by_level[float(f)], iterations=evaluations, capacity=float(capacity), capacity_exact=bool(exact))
        for f in requested
    ]
    return PressTrace(results, float(capacity), bool(exact), evaluations)


def _settle(
    st: Structure,
    contact: RigidContact,
    trace: Trace,
    levels: np.ndarray,
    reached: list[tuple[int, str, str]],
    capacity: float,
    exact: bool,
    controls: _Controls,
) -> tuple[dict[float, PressResult], int, float, bool]:
    """Each level's PressResult from the trace, re-converged with the real contact law where it was reached.

    Each level's re-convergence starts from the correction the last one made (see `reconverge`).
    Where one fails, that force is traced again with the real law, to Newton's tolerance: its
    states are the results. Returns the results by level (N), the Newton evaluations of the trace
    and the re-convergence, and the capacity (N) and its exactness, lowered to the real law's limit
    when a retrace meets one.
    """
    evaluations = trace.solver.evaluations
    by_level: dict[float, PressResult] = {}
    retraced: list[tuple[float, float]] = []  # (level N, the limit N a real-law retrace of it met)
    shift = None
    for level, (index, level_status, level_reason) in zip(levels, reached):
        final = trace.path[index]
        if level_status == "ok" and trace.solver.contact is not contact:
            final, spent = reconverge(
                st, contact, controls.options, final, trace.levels[index], controls.path_smoothing, shift
            )
            evaluations += spent
            if final is None:
                # Rare: trace this force again with the real law all the way, to the final tolerance
                # (nothing re-converges a real-law path's states).
                again = press_forces(
                    st,
                    contact,
                    [level],
                    steps=controls.steps,
                    max_delta=controls.max_delta,
                    options=controls.options,
                    path_smoothing=1.0,
                    path_tol=controls.options.tol,
                )
                evaluations += again.iterations
                by_level[float(level)] = again.results[0]
                if again.capacity_exact:
                    retraced.append((float(level), again.capacity))
                continue
            shift = (final.u - trace.path[index].u, final.delta - trace.path[index].delta)  # for the next level
        by_level[float(level)] = result_at(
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
    capacity, exact = _real_limit(by_level, retraced, capacity, exact)
    return by_level, evaluations, capacity, exact


def _real_limit(
    by_level: dict[float, PressResult], retraced: list[tuple[float, float]], capacity: float, exact: bool
) -> tuple[float, bool]:
    """The capacity (N) and its exactness once the retraces of single forces are in, `by_level` mended in place.

    A retrace with the real law that meets a limit below the trace's says the smoother path passed
    a force the real law cannot reach, and its limit is the capacity. Unless the real law reached a
    higher force from the path (re-converged there): the retrace, starting afresh from the open
    finger, took another branch, and its limit says nothing. That force's state is then not known:
    failed, not over-shot.
    """
    reached = [f for f, r in by_level.items() if r.status == "ok"]
    for level, limit in retraced:
        if reached and max(reached) > limit:
            r = by_level[level]
            reason = f"a real-law retrace met a limit at {limit:.3g} N that the trace passed ({max(reached):.3g} N ok)"
            by_level[level] = replace(r, status="failed", reason=reason)
        elif not exact or limit < capacity:
            capacity, exact = limit, True
    return capacity, exact

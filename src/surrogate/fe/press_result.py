"""What a force-controlled closing returns: the state at one force (PressResult) and the whole trace (PressTrace)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._bordered import Point
from .assembly import DOF
from .contact import ContactState, RigidContact
from .solver import Structure

__all__ = ["PressResult", "PressTrace", "result_at"]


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


def result_at(
    st: Structure,
    contact: RigidContact,
    final: Point,
    status: str,
    reason: str,
    path: list[Point],
    levels: list[float],
    capacity: float,
    exact: bool,
) -> PressResult:
    """The PressResult at the equilibrium `final`: its base reactions and stresses, the path up to it as history.

    `levels` are the path's force levels, N; iterations stay 0 for the caller to fill in.
    """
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

"""A press result scored as a grasp: the deformed flank, its winding number, stress and over-shot rules."""

from __future__ import annotations

import time

import numpy as np

from .fe.press_result import PressResult
from .frame import Frame
from .grasp_types import GraspOptions, GraspResult, GraspState
from .materials import Material
from .quality import OvershotRules, grasp_quality, overshot_reason, self_intersects, winding_number

__all__ = ["failed", "length_in_contact", "resample_polyline", "score"]


def resample_polyline(points: np.ndarray, n: int) -> np.ndarray:
    """(n, 2) points at equal arc-length spacing along a (k, 2) polyline, ends included."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    target = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(target, s, points[:, 0]), np.interp(target, s, points[:, 1])])


def score(
    frame: Frame,
    material: Material,
    result: PressResult,
    force: float,
    centre: np.ndarray,
    opts: GraspOptions,
    penetration: float,
    wall_time: float,
    keep_state: bool,
) -> GraspResult:
    """The GraspResult of a press `result` at target `force`, N: flank, winding number, stress, over-shot rules.

    `centre` is the object centre before closing (finger frame, mm); `penetration` the deepest, mm.
    """
    u = result.displacements
    deformed = frame.nodes + u[:, :2]
    flank_nodes = deformed[frame.front]
    object_centre = centre - np.array([result.delta, 0.0])
    raw = winding_number(flank_nodes, object_centre)
    max_stress = float(np.max(result.stress))
    contact_length = length_in_contact(result.contact.point, result.contact.active)

    status, reason = "ok", ""
    if result.status == "failed":
        status, reason = "failed", result.reason
    elif result.status == "unreachable":
        status, reason = "overshot", f"target force unreachable ({result.reason})"
    else:
        reason = overshot_reason(
            max_stress,
            material.yield_strength,
            self_intersects(deformed, frame.elements, frame.front_elements),
            OvershotRules(opts.safety_factor),
        )
        status = "overshot" if reason else "ok"
    state = None
    if keep_state:
        state = GraspState(
            frame=frame,
            displacements=u,
            object_centre=object_centre,
            contact_points=result.contact.point,
            contact_forces=result.contact.force,
            gaps=result.contact.gap,
            reactions=result.reactions,
            history=result.history,
        )
    return GraspResult(
        status=status,
        reason=reason,
        force=force,
        contact_force=result.force_reached,
        base_displacement=result.delta,
        max_deflection=float(np.max(np.linalg.norm(u[frame.front, :2], axis=1))),
        max_stress=max_stress,
        contact_length=contact_length,
        flank=resample_polyline(flank_nodes, opts.n_stations),
        quality=grasp_quality(raw) if status == "ok" else 0.0,
        raw_winding=raw,
        max_penetration=penetration,
        iterations=result.iterations,
        wall_time=wall_time,
        state=state,
        capacity=result.capacity,
        capacity_exact=result.capacity_exact,
    )


def length_in_contact(points: np.ndarray, active: np.ndarray) -> float:
    """Deformed flank length carried by the contact points in contact, mm (tributary lengths)."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    tributary = 0.5 * (np.r_[0.0, seg] + np.r_[seg, 0.0])
    return float(np.sum(tributary[active]))


def failed(force: float, reason: str, n_stations: int, start: float) -> GraspResult:
    """The result of a case that raised before it could be scored: NaN outputs, quality 0."""
    nan = float("nan")
    return GraspResult(
        status="failed",
        reason=reason,
        force=force,
        contact_force=nan,
        base_displacement=nan,
        max_deflection=nan,
        max_stress=nan,
        contact_length=nan,
        flank=np.full((n_stations, 2), nan),
        quality=0.0,
        raw_winding=nan,
        max_penetration=nan,
        iterations=0,
        wall_time=time.perf_counter() - start,
    )

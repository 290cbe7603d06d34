"""One grasp: build the finger, press it against the object to the target force (or forces), score it."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ._checks import finite_number, whole_number
from .fe.closing import PressResult, press_forces
from .fe.contact import RigidContact
from .fe.solver import NewtonOptions, Structure
from .geometry import FingerGeometry, FinRayDesign, Frame, build_frame
from .materials import TPU95A, Material
from .objects import Superquadric
from .quality import OvershotRules, grasp_quality, overshot_reason, self_intersects, winding_number

__all__ = ["GraspResult", "GraspOptions", "GraspState", "simulate_grasp", "simulate_forces", "resample_polyline"]

STATUSES = ("ok", "overshot", "failed")


@dataclass(frozen=True)
class GraspOptions:
    """Controls of one grasp simulation.

    Args:
        gap: initial clearance between the front flank's outer surface and the object, mm (>= 0).
        grasp_height: height of the object centre above the base, mm; L/2 when None.
        max_delta: stroke limit of the base after first touch, mm; when None, the bases of the two
            mirrored fingers meeting (delta = a1 + gap).
        penalty: contact penalty stiffness per N of target force and per 1/t, so that a single
            node's penetration stays below t / penalty.
        smoothing: width of the smoothed penalty law as a fraction of t.
        contact_spacing: largest distance between contact points along the flank, as a fraction
            of t, the same everywhere. None chooses it per flank element from the sharpest part of
            the object that element can touch (radius rho, grown by t/2 by the flank's half
            thickness) so that the surface between points sags by at most 1e-3 t:
            spacing = sqrt(8 (rho + t/2) 1e-3 t), within [0.05 t, 0.5 t]; see `contact_spacings`.
        contact_reach: mm; an element can touch the part of the object's facing side whose height
            lies within this of its own (the flank slides along the object as it wraps, by up to
            11.6 mm at 7 N on the dataset's box: benchmarks/contact_reach.py).
        max_penetration: allowed penetration as a fraction of t; the penalty is raised until met.
        safety_factor: allowed stress = yield / safety_factor.
        n_stations: points of the resampled front flank.
        steps: initial number of force increments.
        tol: Newton residual tolerance relative to the target force.
        max_iter: Newton iterations per force increment before it is cut back.
        path_smoothing: the loading path is traced with a contact law this many times smoother
            (and a 1e-5 tolerance), then the final state is re-converged with the real one.
    """

    gap: float = 1.0
    grasp_height: float | None = None
    max_delta: float | None = None
    penalty: float = 200.0
    smoothing: float = 3e-3
    contact_spacing: float | None = None
    contact_reach: float = 20.0
    max_penetration: float = 0.01
    safety_factor: float = 1.0
    n_stations: int = 64
    steps: int = 2
    tol: float = 1e-8
    max_iter: int = 30
    path_smoothing: float = 3.0

    def __post_init__(self) -> None:
        checks = {
            "gap": (self.gap, lambda v: v >= 0, ">= 0 mm"),
            "penalty": (self.penalty, lambda v: v > 0, "> 0"),
            "smoothing": (self.smoothing, lambda v: 0 < v < 0.1, "in (0, 0.1)"),
            "max_penetration": (self.max_penetration, lambda v: 0 < v < 1, "in (0, 1)"),
            "tol": (self.tol, lambda v: 0 < v < 1e-2, "in (0, 0.01)"),
            "path_smoothing": (self.path_smoothing, lambda v: 1 <= v <= 1000, "in [1, 1000]"),
            "contact_reach": (self.contact_reach, lambda v: v >= 0, ">= 0 mm"),
        }
        for key, (value, ok, allowed) in checks.items():
            if not (finite_number(value) and ok(value)):
                raise ValueError(f"{key} = {value!r}: must be {allowed}")
        for key in ("grasp_height", "max_delta", "contact_spacing"):
            value = getattr(self, key)
            if value is not None and not (finite_number(value) and value > 0):
                raise ValueError(f"{key} = {value!r} mm: must be > 0 or None")
        if not (whole_number(self.n_stations) and self.n_stations >= 2):
            raise ValueError(f"n_stations = {self.n_stations!r}: must be an integer >= 2")
        if not (whole_number(self.max_iter) and self.max_iter >= 1):
            raise ValueError(f"max_iter = {self.max_iter!r}: must be an integer >= 1")
        if not (whole_number(self.steps) and self.steps >= 1):
            raise ValueError(f"steps = {self.steps!r}: must be an integer >= 1")
        OvershotRules(self.safety_factor)


@dataclass(frozen=True)
class GraspState:
    """The full deformed state, for plots and checks (kept only on request)."""

    frame: Frame
    displacements: np.ndarray  # (n, 3) finger frame
    object_centre: np.ndarray  # (2,) finger frame, mm
    contact_points: np.ndarray  # (k, 2) front-flank surface points, mm
    contact_forces: np.ndarray  # (k, 2) force on the finger, N
    gaps: np.ndarray  # (k,) mm
    reactions: np.ndarray  # (n, 3) base reactions
    history: list[tuple[float, float]] = field(default_factory=list)


@dataclass(frozen=True)
class GraspResult:
    """Outputs of one grasp (DESIGN.md, "Grasp simulation").

    Attributes:
        status: "ok", "overshot" or "failed"; reason says why when not ok.
        force: target closing force, N.
        contact_force: closing force reached, N.
        base_displacement: base travel delta after the start, mm.
        max_deflection: largest front-flank displacement relative to the base, mm.
        max_stress: max over elements of |N|/A + |M| c / I, MPa.
        contact_length: deformed front-flank length in contact, mm.
        flank: (n_stations, 2) deformed front flank at equal arc-length stations, base to tip, mm.
        quality: w_G = 2 |w| (paper Eq. 3), 0 when over-shot or failed.
        raw_winding: w of one finger around the object centre, kept beside a zeroed quality.
        max_penetration: deepest penetration of the object into the flank surface, mm.
        iterations: Newton iterations; wall_time: seconds.
        capacity: the largest closing force the finger brings to bear on this object, N, when
            capacity_exact (a limit point or the stroke limit was met); else a lower bound (the
            target force, or the probe force when one was given and reached).
    """

    status: str
    reason: str
    force: float
    contact_force: float
    base_displacement: float
    max_deflection: float
    max_stress: float
    contact_length: float
    flank: np.ndarray
    quality: float
    raw_winding: float
    max_penetration: float
    iterations: int
    wall_time: float
    state: GraspState | None = None
    capacity: float = float("nan")
    capacity_exact: bool = False


def resample_polyline(points: np.ndarray, n: int) -> np.ndarray:
    """(n, 2) points at equal arc-length spacing along a (k, 2) polyline, ends included."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    target = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(target, s, points[:, 0]), np.interp(target, s, points[:, 1])])


# A target force this many times the highest force a failed trace reached is retraced towards
# that multiple (see simulate_forces).
FAR_BEYOND = 4.0


def _check_force(force: float, name: str) -> float:
    if not finite_number(force) or force <= 0:
        raise ValueError(f"{name} = {force!r} N: grasp force must be a finite number > 0")
    return float(force)


def simulate_grasp(
    design: FinRayDesign,
    obj: Superquadric,
    force: float,
    *,
    material: Material = TPU95A,
    geometry: FingerGeometry | None = None,
    keep_state: bool = False,
    probe_force: float | None = None,
    **options: object,
) -> GraspResult:
    """Press one fin-ray finger against a rigid superquadric with closing force F and score it.

    Args:
        design: rib thickness a and spacing h (mm).
        obj: the object; its centre is placed at (t/2 + gap + a1, grasp_height).
        force: target closing force F, N.
        material: the finger's material.
        geometry: finger dimensions; DESIGN.md's defaults when None.
        keep_state: attach the full deformed state (GraspState) for plotting.
        probe_force: N; when above `force`, keep closing past F up to it to measure the
            finger's capacity on this object (the grasp is still scored at F).
        **options: fields of GraspOptions (gap, grasp_height, safety_factor, ...).
    Returns:
        GraspResult. A case that does not converge returns status "failed" with its reason;
        invalid inputs raise ValueError.
    """
    force = _check_force(force, "force")
    return simulate_forces(
        design,
        obj,
        [force],
        material=material,
        geometry=geometry,
        keep_state=keep_state,
        probe_force=probe_force,
        **options,
    )[0]


def simulate_forces(
    design: FinRayDesign,
    obj: Superquadric,
    forces: Sequence[float] | np.ndarray,
    *,
    material: Material = TPU95A,
    geometry: FingerGeometry | None = None,
    keep_state: bool = False,
    probe_force: float | None = None,
    **options: object,
) -> list[GraspResult]:
    """One press of the finger against the object, scored at each of several closing forces.

    The closing is traced once, through every force in turn (and on to `probe_force` for the
    capacity); each force's state is re-converged with the real contact law and scored as
    `simulate_grasp` scores it. The contact penalty is set by the highest force, so that every
    state keeps its penetration within `max_penetration`; a force's result therefore matches
    `simulate_grasp` at that force alone to within that penetration.

    Args:
        design, obj, material, geometry, keep_state, options: as `simulate_grasp`.
        forces: (K,) closing forces, N, each finite and > 0, in any order.
        probe_force: N; when above the highest force, keep closing past it up to this force to
            measure the finger's capacity on this object.
    Returns:
        K GraspResults in the order of `forces`, sharing the trace's capacity, its Newton
        evaluations (`iterations`) and its wall time. A force the finger cannot reach (past a
        limit point or the stroke limit) is "overshot" with the last converged state, and a
        trace that stops converging makes its remaining forces "failed"; the others stand.
    """
    start = time.perf_counter()
    if not isinstance(design, FinRayDesign):
        raise ValueError(f"design = {design!r}: expected a FinRayDesign(a, h)")
    if not isinstance(obj, Superquadric):
        raise ValueError(f"obj = {obj!r}: expected a Superquadric(a1, a2, e2)")
    if isinstance(forces, (str, bytes)) or not hasattr(forces, "__len__") or len(forces) == 0:
        raise ValueError(f"forces = {forces!r}: expected a non-empty list of forces in N")
    targets = [_check_force(f, "forces") for f in forces]
    if probe_force is not None:
        _check_force(probe_force, "probe_force")
    unknown = set(options) - set(GraspOptions.__dataclass_fields__)
    if unknown:
        raise ValueError(f"unknown options {sorted(unknown)}: allowed are {sorted(GraspOptions.__dataclass_fields__)}")
    opts = GraspOptions(**options)  # type: ignore[arg-type]
    g = geometry or FingerGeometry()
    frame = build_frame(design, g)
    height = g.L / 2 if opts.grasp_height is None else opts.grasp_height
    if height >= g.L:
        raise ValueError(f"grasp_height = {height} mm: must be below the finger length L = {g.L} mm")
    centre = np.array([g.t / 2 + opts.gap + obj.a1, height])
    max_delta = obj.a1 + opts.gap if opts.max_delta is None else opts.max_delta

    spacing = (
        contact_spacings(obj, frame, height, g.t, opts.contact_reach)
        if opts.contact_spacing is None
        else opts.contact_spacing * g.t
    )
    try:
        st = Structure(frame, material)
        newton = NewtonOptions(tol=opts.tol, max_iter=opts.max_iter)

        def trace_with(forces: list[float]) -> tuple[list[PressResult], list[float]]:
            # The penalty that keeps the penetration in bounds at the highest force, stiffened
            # tenfold while a reached state penetrates further.
            penalty = opts.penalty * max(forces) / g.t
            for _ in range(4):
                contact = RigidContact.on_flank(frame, obj, centre, penalty, opts.smoothing * g.t, spacing)
                trace = press_forces(
                    st,
                    contact,
                    forces,
                    steps=opts.steps,
                    max_delta=max_delta,
                    options=newton,
                    path_smoothing=opts.path_smoothing,
                    probe=probe_force,
                )
                penetrations = [max(0.0, -float(np.min(r.contact.gap))) for r in trace.results]
                reached = [p for p, r in zip(penetrations, trace.results) if r.status == "ok"]
                if not reached or max(reached) <= opts.max_penetration * g.t:
                    break
                penalty *= 10.0
            return trace.results, penetrations

        results, penetrations = trace_with(targets)
        got = max(r.force_reached for r in results)
        if any(r.status == "failed" for r in results) and 0 < FAR_BEYOND * got < max(targets):
            # A force far beyond the finger's reach takes steps (and a penalty) sized for it, too
            # coarse to follow the fold the trace meets long before: trace once more towards a few
            # times the force it reached. A capped force the finger cannot reach stands for the
            # larger one it replaced (over-shot at the same limit point); one it can reach says
            # nothing about the larger one, which stays failed.
            capped = [min(f, FAR_BEYOND * got) for f in targets]
            again, again_penetrations = trace_with(capped)
            for i, (c, f, r) in enumerate(zip(capped, targets, again)):
                if results[i].status == "failed" and r.status != "failed" and (c == f or r.status == "unreachable"):
                    results[i], penetrations[i] = r, again_penetrations[i]
    except (ArithmeticError, np.linalg.LinAlgError, ValueError) as err:
        return [_failed(f, f"{type(err).__name__}: {err}", opts.n_stations, start) for f in targets]

    elapsed = time.perf_counter() - start
    return [
        _score(frame, material, r, f, centre, opts, p, elapsed, keep_state)
        for r, f, p in zip(results, targets, penetrations)
    ]


def _score(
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
    u = result.displacements
    deformed = frame.nodes + u[:, :2]
    flank_nodes = deformed[frame.front]
    object_centre = centre - np.array([result.delta, 0.0])
    raw = winding_number(flank_nodes, object_centre)
    max_stress = float(np.max(result.stress))
    contact_length = _contact_length(result.contact.point, result.contact.active)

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


def contact_spacing(obj: Superquadric, t: float, sag: float = 1e-3) -> float:
    """Contact-point spacing (mm) that resolves the object's sharpest point for flank thickness t.

    The flank surface touches the object where its axis touches the object grown by t/2, whose
    sharpest radius is rho_min + t/2; a chord of length s on it sags by s^2 / (8 radius).
    """
    return _sag_spacing(obj.min_curvature_radius, t, sag)


def _sag_spacing(radius: float, t: float, sag: float) -> float:
    """Chord length (mm) on a surface of radius `radius` + t/2 that sags by sag * t, in [0.05 t, 0.5 t]."""
    s = math.sqrt(8.0 * (radius + t / 2) * sag * t)
    return min(max(s, 0.05 * t), 0.5 * t)


def contact_spacings(
    obj: Superquadric, frame: Frame, height: float, t: float, reach: float, sag: float = 1e-3
) -> np.ndarray:
    """Contact-point spacing (mm) of each front-flank element, (k,) in frame.front_elements order.

    Each element gets the spacing `contact_spacing` asks for the sharpest point of the object's
    side facing the finger (x <= 0 about its centre) whose height, with the object centred at
    `height` mm above the base, lies within `reach` mm of the element's own heights; an element
    that no part of the object comes that near gets the coarsest, 0.5 t. A pointed object's tip
    then asks for fine points only where the flank can meet it.
    """
    phi = np.linspace(0.5 * math.pi, 1.5 * math.pi, 2001)  # the facing half, its axis point included
    with np.errstate(over="ignore", invalid="ignore"):  # e2 > 1: the axis points, set to 0 below
        c, curvature = obj.curvature(phi)
    rho = np.where(curvature > 0, 1.0 / np.maximum(curvature, 1e-300), np.inf)
    if obj.e2 > 1.0:
        rho[[0, len(phi) // 2, -1]] = 0.0  # pointed axis points: infinite curvature
    y = height + c[:, 1]
    ends = frame.nodes[frame.elements[frame.front_elements]][:, :, 1]  # (k, 2) heights, mm
    lo, hi = ends.min(axis=1) - reach, ends.max(axis=1) + reach
    order = np.argsort(y)
    ys, rs = y[order], rho[order]
    spacings = np.full(len(lo), 0.5 * t)
    for e, (a, b) in enumerate(zip(np.searchsorted(ys, lo), np.searchsorted(ys, hi, side="right"))):
        if b > a:
            spacings[e] = _sag_spacing(float(np.min(rs[a:b])), t, sag)
    return spacings


def _contact_length(points: np.ndarray, active: np.ndarray) -> float:
    """Deformed flank length carried by the contact points in contact, mm (tributary lengths)."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    tributary = 0.5 * (np.r_[0.0, seg] + np.r_[seg, 0.0])
    return float(np.sum(tributary[active]))


def _failed(force: float, reason: str, n_stations: int, start: float) -> GraspResult:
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

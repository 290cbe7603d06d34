"""One grasp: build the finger, press it against the object to the target force (or forces), score it."""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from ._checks import finite_number
from .contact_points import contact_spacing as contact_spacing
from .fe._bordered import PressNewton
from .fe.assembly import one_blas_thread
from .fe.press_result import PressResult
from .geometry import FingerGeometry, FinRayDesign, build_frame
from .grasp_score import failed, resample_polyline, score
from .grasp_types import STATUSES as STATUSES
from .grasp_types import GraspOptions, GraspResult, GraspState
from .materials import TPU95A, Material
from .objects import Superquadric
from .placement import Closing, grasp_height

__all__ = [
    "GraspResult",
    "GraspOptions",
    "GraspState",
    "closing_newton",
    "simulate_grasp",
    "simulate_forces",
    "resample_polyline",
]

# The revision of the solver's answers. It is part of the physics hash, so that a dataset (or a cached
# FE optimum) made by an earlier solver is refused rather than mixed with this one's: raise it when
# the answers change beyond the Newton tolerance (2: limit points closed in on to 0.2% and refused
# jumps across folds, which move capacities near a fold by up to a few percent; 3: a real-law
# retrace's limit below a force the trace reached no longer lowers the capacity; 4: a failed increment
# is halved from its own span, not retried as it was, which changes the path near a fold: over the 4096
# tpu95a cases 56 capacities move by more than 1%, the largest by 16%, and 9 exact ones become bounds
# while 11 bounds become exact; 5: the top of the closing curve is found with the closing held, and a
# failed increment is retried from the last equilibrium only where that does not repeat its first
# step: over 128 sampled dataset cases a trace takes 0.86x the Newton evaluations, the median
# capacity moves by 2e-5 and 4 by more than 0.5% (the largest by 1.5%, where the closing curve is
# wavy), no row's status changes; benchmarks/fold_search.py holds the capacity to the curve's top;
# 6: each level's re-convergence to the real law starts from the last level's correction, and a
# real-law retrace converges to Newton's tolerance, where its states stood at the path's (1e-4 of
# the force): over the 3072 tpu95a traces 0.894x the Newton evaluations; 18 cases change, all near
# a fold and all but two on pointed objects (e2 > 1.2): 22 rows change status (7 failed become ok,
# their states re-converged where a retrace took another branch) and 10 capacities move by more
# than 1% either way (where more levels re-converge, the real law reaches higher forces on the
# path's branch; where a retrace now follows the real law to Newton's tolerance, it meets limits a
# loose retrace stepped across); the other rows move by at most 1e-4 of the contact force and 0.003 mm
# of the flank (235 rows of 187 cases beyond 1e-6 mm: the retraced and re-converged ones); a
# single force is traced as before, bit for bit).
FE_REVISION = 6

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
    targets, opts = _checked(design, obj, forces, probe_force, options)
    g = geometry or FingerGeometry()
    frame = build_frame(design, g)
    height = grasp_height(g, opts)
    try:
        closing = Closing.placed(frame, material, obj, g, opts, height, probe_force)
        with one_blas_thread():
            results, penetrations = _retraced_far_beyond(closing, targets, *closing.trace(targets))
    except (ArithmeticError, np.linalg.LinAlgError, ValueError) as err:
        return [failed(f, f"{type(err).__name__}: {err}", opts.n_stations, start) for f in targets]

    elapsed = time.perf_counter() - start
    return [
        score(frame, material, r, f, closing.centre, opts, p, elapsed, keep_state)
        for r, f, p in zip(results, targets, penetrations)
    ]


def compile_kernels() -> None:
    """Compile every numba kernel a dataset trace runs, into numba's cache, by tracing one small case
    to two forces and the probe (a batch of dataset traces compiled no other kernel, checked on 16
    of them): 15 s on a fresh clone, a second once cached."""
    simulate_forces(FinRayDesign(0.8, 10.0), Superquadric(30.0, 30.0, 1.0), [1.0, 3.0], probe_force=7.5)


def _checked(
    design: FinRayDesign,
    obj: Superquadric,
    forces: Sequence[float] | np.ndarray,
    probe_force: float | None,
    options: dict[str, object],
) -> tuple[list[float], GraspOptions]:
    """The target forces (N) and GraspOptions of a simulate_forces call; ValueError naming what is wrong."""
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
    return targets, GraspOptions(**options)  # type: ignore[arg-type]


def closing_newton(
    design: FinRayDesign,
    obj: Superquadric,
    force: float,
    *,
    material: Material = TPU95A,
    geometry: FingerGeometry | None = None,
    path_law: bool = False,
    **options: object,
) -> PressNewton:
    """The Newton that simulate_forces closes with when `force`, N, is its highest force.

    The finger, the object placed and its contact law: the real one, or the loading path's
    (`path_smoothing` times smoother, on which the capacity is measured) where `path_law`. For
    checking a trace against its closing curve (`surrogate.fe._fold.closing_curve`); the penalty
    is the first one tried (simulate_forces stiffens it where a state penetrates too far).
    """
    targets, opts = _checked(design, obj, [force], None, options)
    g = geometry or FingerGeometry()
    frame = build_frame(design, g)
    closing = Closing.placed(frame, material, obj, g, opts, grasp_height(g, opts), None)
    law = closing.contact(opts.penalty * targets[0] / g.t, opts.path_smoothing if path_law else 1.0)
    return PressNewton(closing.st, law, closing.newton)


def _retraced_far_beyond(
    closing: Closing, targets: list[float], results: list[PressResult], penetrations: list[float]
) -> tuple[list[PressResult], list[float]]:
    """The results, with failed forces far beyond the finger's reach replaced by a retrace towards FAR_BEYOND times it.

    A force far beyond the finger's reach takes steps (and a penalty) sized for it, too coarse to
    follow the fold the trace meets long before: trace once more towards a few times the force it
    reached. A capped force the finger cannot reach stands for the larger one it replaced (over-shot
    at the same limit point); one it can reach says nothing about the larger one, which stays failed.
    """
    got = max(r.force_reached for r in results)
    if not (any(r.status == "failed" for r in results) and 0 < FAR_BEYOND * got < max(targets)):
        return results, penetrations
    capped = [min(f, FAR_BEYOND * got) for f in targets]
    again, again_penetrations = closing.trace(capped)
    results, penetrations = list(results), list(penetrations)
    for i, (c, f, r) in enumerate(zip(capped, targets, again)):
        if results[i].status == "failed" and r.status != "failed" and (c == f or r.status == "unreachable"):
            results[i], penetrations[i] = r, again_penetrations[i]
    return results, penetrations

"""The top of the closing-force curve, found with the closing held: there a limit point is a regular maximum.

Under force control the bordered system turns singular at a limit point of F(delta), so Newton
fails ever more often as the increments close in on it (a quarter of a dataset trace's Newton
evaluations went on such failures). With delta held, the finger's own stiffness K stays regular
through the fold, and F(delta) is a smooth curve whose slope dF/d(delta) falls through zero at the
top: a secant on that slope finds it in a few solves, and the cubic through the two states that
bracket it gives the force there, once the force is seen falling past it. Where the curve rises on
instead, the path goes on under force control from the states it passed. Over the dataset's box
this spares 14-17% of a trace's Newton evaluations, and puts the capacity at the top of the curve
marched in 0.02 mm steps (`closing_curve`) to a median 2e-5 (benchmarks/fold_search.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._bordered import Point, PressNewton, newton

__all__ = ["closing_curve", "closing_peak", "limit_estimate"]

MAX_SOLVES = 8  # held-closing solves before the search gives up (it takes 2-4 where it succeeds)


@dataclass(frozen=True)
class _Sample:
    """An equilibrium with the closing held, and the closing curve there."""

    point: Point
    force: float  # closing force, N
    slope: float  # dF/d(delta), N/mm

    @property
    def delta(self) -> float:
        return self.point.delta


def closing_peak(
    solver: PressNewton, start: Point, guess: float, resolution: float, tol: float, cap: float, stroke_end: float
) -> tuple[tuple[float, str] | None, list[Point]]:
    """The largest closing force past the equilibrium `start` along the closing: ((force N, why it ends), []).

    Args:
        solver: the path's Newton (its contact law).
        start: an equilibrium of the path whose closing still stiffens.
        guess: the extrapolated limit point ahead, N (at least start's force).
        resolution: how close (N) the force found must lie to the curve's top.
        tol: residual tolerance, N; cap: penetration cap of a Newton step, mm.
        stroke_end: delta (mm) where the stroke runs out.
    Returns:
        (force, reason): the limit point, or the force at the stroke's end where the curve still
        rises there; or None where the search cannot stand behind a top (a Newton with the closing
        held fails, the curve is not smooth between two states, or its slope rises again: contact
        spreading, no fold), with the equilibria past `start` on the curve as it rose smoothly
        (forces ascending; empty where it was not smooth), from which the path can go on.
    """
    k0 = solver.closing_slope(start)
    if k0 is None or not k0 > 0:
        return None, []
    samples = [_Sample(start, float(start.cs.total), k0)]
    # Half way to the top of the parabola through start (its slope falls like sqrt(top - F)): the
    # estimate can lie a percent above the real top, and a held closing well past it fails.
    delta = start.delta + max(guess - samples[0].force, resolution) / k0
    confirmed = False  # whether the force has been seen falling past the first bracket
    for _ in range(MAX_SOLVES):
        at_stroke = delta >= stroke_end
        s = _held(solver, samples, min(delta, stroke_end), tol, cap)
        if s is None:
            # Too far for Newton from the tangent: half as far from the last state still rising.
            below = max((x.delta for x in samples if x.slope > 0 and x.delta < delta), default=start.delta)
            delta = below + 0.5 * (min(delta, stroke_end) - below)
            continue
        samples = sorted([*samples, s], key=lambda x: x.delta)
        if not _smooth(samples, resolution):
            return None, []
        if at_stroke and s.slope > 0:
            return (s.force, f"stroke limit: the closing force reaches {s.force:.3g} N where the stroke ends"), []
        if not confirmed and _bracket(samples) is not None:
            samples, confirmed = _confirmed(solver, samples, tol, cap, stroke_end)
            if not confirmed:
                break
        found = _next_delta(samples, resolution)
        if found is None:
            break
        if isinstance(found, tuple):
            return (found[0], f"limit point: the closing force peaks at {found[0]:.3g} N"), []
        delta = found
    return None, _rising(samples)


def _bracket(samples: list[_Sample]) -> tuple[_Sample, _Sample] | None:
    """The first neighbours (by delta) whose slope turns from rising to not: a top between them."""
    return next(((a, b) for a, b in zip(samples, samples[1:]) if a.slope > 0 >= b.slope), None)


def _confirmed(
    solver: PressNewton, samples: list[_Sample], tol: float, cap: float, stroke_end: float
) -> tuple[list[_Sample], bool]:
    """The samples with one more past the bracket's far end, and whether the force falls there.

    The slope at a single state can turn negative where a contact point enters while the force
    goes on rising (a kink far below the resolution): a top stands only once the force itself falls.
    """
    a, b = _bracket(samples)
    beyond = min(b.delta + 0.5 * (b.delta - a.delta), stroke_end)
    c = _held(solver, samples, beyond, tol, cap) if beyond > b.delta else None
    if c is None:
        return samples, beyond <= b.delta  # at the stroke's end b stands; else unconfirmed
    return sorted([*samples, c], key=lambda x: x.delta), c.force < b.force


def _rising(samples: list[_Sample]) -> list[Point]:
    """The states after the first sample, by delta, that the path can go on from: up to the first
    whose force does not rise or whose closing does not stiffen (a top may lie past it)."""
    rising: list[Point] = []
    for a, b in zip(samples, samples[1:]):
        if not (b.slope > 0 and b.force > a.force):
            break
        rising.append(b.point)
    return rising


def _held(solver: PressNewton, samples: list[_Sample], delta: float, tol: float, cap: float) -> _Sample | None:
    """The equilibrium with the closing held at `delta`, mm, from the tangent of the nearest sample."""
    near = min(samples, key=lambda x: abs(x.delta - delta))
    tangent = solver.closing_tangent(near.point)
    if tangent is None:
        return None
    u = near.point.u + tangent * (delta - near.delta)
    p, ok, _ = newton(solver, solver.at(u, delta, None, near=near.point), None, tol, cap)
    slope = solver.closing_slope(p) if ok else None
    return None if slope is None else _Sample(p, float(p.cs.total), slope)


def _smooth(samples: list[_Sample], resolution: float) -> bool:
    """Whether neighbouring samples lie on one smooth curve, to within `resolution`, N.

    Between two states on one smooth branch the secant slope lies between the slopes at its ends
    (where the slope is monotone, as it is close to a top). A held closing can land on another
    branch (the flank snapping past a pointed tip): the force then jumps, and the secant falls far
    outside that range. Contact points entering make the force jitter by far less than the resolution.
    """
    for a, b in zip(samples, samples[1:]):
        span = b.delta - a.delta
        secant = (b.force - a.force) / max(span, 1e-300)
        lo, hi = sorted((a.slope, b.slope))
        if max(lo - secant, secant - hi, 0.0) * span > resolution:
            return False
    return True


def _next_delta(samples: list[_Sample], resolution: float) -> float | tuple[float] | None:
    """Where to hold the closing next (mm), (the top force N,) once it is known within `resolution`,
    or None where the slope does not fall towards a top."""
    bracket = [(a, b) for a, b in zip(samples, samples[1:]) if a.slope > 0 >= b.slope]
    if bracket:
        a, b = bracket[0]
        t, top = _hermite_top(a, b)
        if top - max(a.force, b.force) <= 0.5 * resolution:
            return (top,)
        return a.delta + t * (b.delta - a.delta)
    # Still rising at every sample: the secant on the slope through the last two puts the top
    # ahead. Aim a little past it, for a state past the top: the top is only known once bracketed
    # (the slope jitters as contact points enter, and a secant that levels off can stop short).
    a, b = samples[-2], samples[-1]
    if not a.slope > b.slope:
        return None  # the slope rises again: no fold in sight here (contact spreading), force control goes on
    ahead = b.slope * (b.delta - a.delta) / (a.slope - b.slope)
    # No further than twice the last step: a longer one could skip a local top of a wavy curve
    # (its first top is the capacity), and a Newton from the tangent fails far out.
    return b.delta + min(1.25 * ahead, 2.0 * (b.delta - a.delta))


def _hermite_top(a: _Sample, b: _Sample) -> tuple[float, float]:
    """(t in [0, 1], force N) at the top of the cubic through a and b with their slopes (a rising, b not)."""
    span = b.delta - a.delta
    fa, fb, ma, mb = a.force, b.force, a.slope * span, b.slope * span
    # F'(t) = A t^2 + B t + C, positive at 0 and not at 1: its first root in [0, 1] is the top.
    A, B, C = 6 * fa + 3 * ma - 6 * fb + 3 * mb, -6 * fa - 4 * ma + 6 * fb - 2 * mb, ma
    if abs(A) < 1e-12 * (abs(B) + abs(C)):
        t = -C / B if B != 0 else 0.5
    else:
        disc = math.sqrt(max(B * B - 4 * A * C, 0.0))
        roots = [r for r in ((-B - disc) / (2 * A), (-B + disc) / (2 * A)) if 0.0 <= r <= 1.0]
        t = min(roots) if roots else 0.5
    t = float(np.clip(t, 0.0, 1.0))
    h = (2 * t**3 - 3 * t**2 + 1) * fa + (t**3 - 2 * t**2 + t) * ma + (3 * t**2 - 2 * t**3) * fb + (t**3 - t**2) * mb
    return t, float(h)


def closing_curve(
    solver: PressNewton, u: np.ndarray, delta: float, tol: float, cap: float, step: float, falls: int = 3
) -> np.ndarray:
    """(m, 2) [delta mm, force N] along the equilibria with the closing held, from (u (3 n,), delta mm) on.

    Marched in steps of `step` mm from each equilibrium's tangent, until the force has fallen
    `falls` steps in a row: the closing curve over its top, an independent check of the capacity
    (tests/test_capacity.py, benchmarks/fold_search.py). `tol` (N) and `cap` (mm) as `newton`'s.
    Raises ArithmeticError where no equilibrium holds the closing (the flank snapping through).
    """
    curve: list[tuple[float, float]] = []
    p = solver.at(u, delta, None)
    while len(curve) <= falls or not np.all(np.diff([f for _, f in curve[-falls - 1 :]]) < 0):
        p, ok, _ = newton(solver, p, None, tol, cap)
        tangent = solver.closing_tangent(p) if ok else None
        if tangent is None:
            raise ArithmeticError(f"no equilibrium holds the closing at delta = {p.delta:.4g} mm")
        curve.append((p.delta, float(p.cs.total)))
        p = solver.at(p.u + tangent * step, p.delta + step, None, near=p)
    return np.array(curve)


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

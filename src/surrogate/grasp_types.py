"""The inputs and outputs of one grasp simulation: its options, its result and (on request) its full state."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._checks import finite_number, whole_number
from .frame import Frame
from .quality import OvershotRules

__all__ = ["GraspOptions", "GraspResult", "GraspState", "STATUSES"]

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
            (and a 1e-4 tolerance), then the final state is re-converged with the real one.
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

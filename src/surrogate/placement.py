"""The finger and the object placed for a press, and its trace through many forces.

`Closing` holds what a trace needs but its forces: the structure, the object's centre before closing,
the stroke, the contact points' spacing and the Newton controls, all as GraspOptions set them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .contact_points import contact_spacings
from .fe.closing import press_forces
from .fe.contact import RigidContact
from .fe.press_result import PressResult
from .fe.solver import NewtonOptions, Structure
from .frame import Frame
from .geometry import FingerGeometry
from .grasp_types import GraspOptions
from .materials import Material
from .objects import Superquadric

__all__ = ["Closing", "grasp_height"]


def grasp_height(g: FingerGeometry, opts: GraspOptions) -> float:
    """The object centre's height above the base, mm; ValueError where it lies beyond the finger."""
    height = g.L / 2 if opts.grasp_height is None else opts.grasp_height
    if height >= g.L:
        raise ValueError(f"grasp_height = {height} mm: must be below the finger length L = {g.L} mm")
    return height


@dataclass(frozen=True)
class Closing:
    """One finger and one placed object: everything a trace of the closing needs but its forces."""

    st: Structure
    obj: Superquadric
    centre: np.ndarray  # (2,) object centre before closing, finger frame, mm
    spacing: float | np.ndarray  # contact-point spacing, mm: one, or (k,) per front-flank element
    t: float  # flank thickness, mm
    max_delta: float  # stroke limit after first touch, mm
    newton: NewtonOptions
    opts: GraspOptions
    probe_force: float | None

    @classmethod
    def placed(
        cls,
        frame: Frame,
        material: Material,
        obj: Superquadric,
        g: FingerGeometry,
        opts: GraspOptions,
        height: float,
        probe_force: float | None,
    ) -> Closing:
        """The finger `frame` of `material` and the object placed at `height`, mm, as GraspOptions say."""
        centre = np.array([g.t / 2 + opts.gap + obj.a1, height])
        max_delta = obj.a1 + opts.gap if opts.max_delta is None else opts.max_delta
        spacing = (
            contact_spacings(obj, frame, height, g.t, opts.contact_reach)
            if opts.contact_spacing is None
            else opts.contact_spacing * g.t
        )
        newton = NewtonOptions(tol=opts.tol, max_iter=opts.max_iter)
        return cls(Structure(frame, material), obj, centre, spacing, g.t, max_delta, newton, opts, probe_force)

    @property
    def frame(self) -> Frame:
        return self.st.frame

    def contact(self, penalty: float, smoother: float = 1.0) -> RigidContact:
        """The contact law with `penalty`, N/mm, and the options' smoothing `smoother` times wider."""
        return RigidContact.on_flank(
            self.frame, self.obj, self.centre, penalty, self.opts.smoothing * self.t * smoother, self.spacing
        )

    def trace(self, forces: list[float]) -> tuple[list[PressResult], list[float]]:
        """One press through `forces`, N: a PressResult and the deepest penetration (mm) per force."""
        opts = self.opts
        # The penalty that keeps the penetration in bounds at the highest force, stiffened
        # tenfold while a reached state penetrates further.
        penalty = opts.penalty * max(forces) / self.t
        for _ in range(4):
            contact = self.contact(penalty)
            trace = press_forces(
                self.st,
                contact,
                forces,
                steps=opts.steps,
                max_delta=self.max_delta,
                options=self.newton,
                path_smoothing=opts.path_smoothing,
                probe=self.probe_force,
            )
            penetrations = [max(0.0, -float(np.min(r.contact.gap))) for r in trace.results]
            reached = [p for p, r in zip(penetrations, trace.results) if r.status == "ok"]
            if not reached or max(reached) <= opts.max_penetration * self.t:
                break
            penalty *= 10.0
        return trace.results, penetrations

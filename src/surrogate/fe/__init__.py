"""The FE core: co-rotational beams, rigid-object contact and Newton solvers (numpy, scipy and numba only)."""

from .closing import PressResult, PressTrace, press, press_forces
from .contact import ContactState, RigidContact
from .solver import FrameResult, NewtonOptions, Structure, solve_frame

__all__ = [
    "ContactState",
    "FrameResult",
    "NewtonOptions",
    "PressResult",
    "PressTrace",
    "RigidContact",
    "Structure",
    "press",
    "press_forces",
    "solve_frame",
]

"""The FE core: co-rotational beams, rigid-object contact and Newton solvers (numpy, scipy and numba only)."""

from .contact import ContactState, RigidContact
from .solver import FrameResult, NewtonOptions, PressResult, Structure, press, solve_frame

__all__ = [
    "ContactState",
    "FrameResult",
    "NewtonOptions",
    "PressResult",
    "RigidContact",
    "Structure",
    "press",
    "solve_frame",
]

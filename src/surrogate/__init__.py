"""surrogate: learn the optimal fin-ray finger design for grasping an object.

The public API; everything else is reached through its module.
"""

from .fe import FrameResult, solve_frame
from .geometry import FingerGeometry, FinRayDesign, Frame, build_frame
from .materials import TPU95A, Material
from .objects import Superquadric
from .quality import grasp_quality, winding_number
from .simulate import GraspResult, simulate_grasp

__version__ = "0.1.0"

__all__ = [
    "FingerGeometry",
    "FinRayDesign",
    "Frame",
    "FrameResult",
    "GraspResult",
    "Material",
    "Superquadric",
    "TPU95A",
    "build_frame",
    "grasp_quality",
    "simulate_grasp",
    "solve_frame",
    "winding_number",
]

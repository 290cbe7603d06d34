"""surrogate: learn the optimal fin-ray finger design for grasping an object.

The public API; everything else is reached through its module.
"""

from pathlib import Path as _Path

from ._kernel_cache import drop_stale_kernels as _drop_stale_kernels
from ._version import __version__ as __version__
from .fe import FrameResult, solve_frame
from .geometry import FingerGeometry, FinRayDesign, Frame, build_frame
from .materials import TPU95A, Material
from .objects import Superquadric
from .quality import grasp_quality, winding_number
from .simulate import GraspResult, simulate_forces, simulate_grasp

# numba loads a cached kernel at its first call, not at import: in time, and it misses edits in other files.
_drop_stale_kernels(_Path(__file__).parent)


def __getattr__(name: str):
    """`surrogate.predict_design` is surrogate.select.predict_design itself (its signature and
    docstring), imported on first use: it brings in torch, which the FE core does not need."""
    if name == "predict_design":
        from .select import predict_design

        return predict_design
    raise AttributeError(f"module 'surrogate' has no attribute {name!r}")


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
    "predict_design",
    "simulate_forces",
    "simulate_grasp",
    "solve_frame",
    "winding_number",
]

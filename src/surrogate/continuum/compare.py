"""The beam frame against the plane continuum of the same finger, under the same push.

Both are loaded by a dead force along -x at the same height (a front-flank frame node): the frame
as a nodal load on the centre line, the continuum as a traction on a patch of the outer surface.
Deflections are compared on the front flank's centre line at the frame's front nodes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..fe import solve_frame
from ..geometry import FingerGeometry, FinRayDesign, build_frame
from ..materials import TPU95A, Material
from .linear import ContinuumResult, finger_linear, flank_heights

__all__ = ["Comparison", "frame_flank", "flank_figures", "compare"]


@dataclass(frozen=True)
class Comparison:
    """Frame against continuum for one design and force.

    Attributes:
        frame_max: max |u| over the frame's front-flank nodes, mm.
        continuum_max: max |u| of the continuum's front centre line at the same heights, mm.
        max_error: frame_max / continuum_max - 1 (positive: the frame is softer).
        rms: RMS over the front-flank nodes of |u_frame - u_continuum|, divided by continuum_max.
        y_load: load height, mm.
        force: total force along -x, N.
    """

    frame_max: float
    continuum_max: float
    max_error: float
    rms: float
    y_load: float
    force: float


def frame_flank(
    design: FinRayDesign,
    geometry: FingerGeometry,
    material: Material,
    force: float,
    y_load: float,
    *,
    steps: int = 1,
) -> np.ndarray:
    """(k, 2) displacement of the frame's front-flank nodes (base to tip), mm, under -force x at y_load.

    Raises RuntimeError when the frame does not reach the full load.
    """
    frame = build_frame(design, geometry)
    y = frame.nodes[frame.front, 1]
    node = frame.front[int(np.argmin(np.abs(y - y_load)))]
    loads = np.zeros((len(frame.nodes), 3))
    loads[node, 0] = -force
    result = solve_frame(frame, material, loads, steps=steps)
    if not result.converged:
        raise RuntimeError(f"the frame did not converge at F = {force} N for a = {design.a}, h = {design.h}")
    return result.displacements[frame.front, :2]


def flank_figures(u_frame: np.ndarray, u_continuum: np.ndarray, y_load: float, force: float) -> Comparison:
    """Max deflections and the RMS difference of two (k, 2) front-flank displacements, mm."""
    u_frame, u_continuum = np.asarray(u_frame), np.asarray(u_continuum)
    if u_frame.shape != u_continuum.shape:
        raise ValueError(f"displacements of shapes {u_frame.shape} and {u_continuum.shape}: expected the same (k, 2)")
    f_max = float(np.max(np.linalg.norm(u_frame, axis=1)))
    c_max = float(np.max(np.linalg.norm(u_continuum, axis=1)))
    rms = float(np.sqrt(np.mean(np.sum((u_frame - u_continuum) ** 2, axis=1)))) / c_max
    return Comparison(f_max, c_max, f_max / c_max - 1.0, rms, y_load, force)


def compare(
    design: FinRayDesign,
    geometry: FingerGeometry | None = None,
    material: Material | None = None,
    *,
    frame_geometry: FingerGeometry | None = None,
    force: float = 0.005,
    y_load: float | None = None,
    across: float = 3.0,
    reference: ContinuumResult | None = None,
    steps: int = 1,
) -> Comparison:
    """A frame against the plane-stress continuum of the same finger.

    Args:
        design: the finger design.
        geometry: the finger; DESIGN.md's defaults when None. The continuum uses its dimensions.
        material: TPU 95A when None.
        frame_geometry: the frame model to test (e.g. geometry.classic()); geometry when None.
            Its dimensions must be geometry's.
        force: total force along -x, N (ignored with a reference: its force is used).
        y_load: load height (snapped to a front-flank node), 0.55 L when None (ignored with a reference).
        across: continuum elements across every member.
        reference: a continuum solved already (finger_linear or finger_nonlinear, read at the frame's
            front-node heights), so that several frames share one solve; the linear continuum when None.
        steps: load steps of the frame solve (1 for a small force; about 10 for 1 N).
    """
    g = geometry or FingerGeometry()
    mat = material or TPU95A
    fg = frame_geometry or g
    heights = flank_heights(design, fg)
    if reference is None:
        reference = finger_linear(design, g, mat, force=force, y_load=y_load, heights=heights, across=across)
    if reference.heights.shape != heights.shape or not np.allclose(reference.heights, heights):
        raise ValueError("reference was read at other heights than the frame's front-flank nodes")
    u_f = frame_flank(design, fg, mat, reference.force, reference.y_load, steps=steps)
    return flank_figures(u_f, reference.displacement, reference.y_load, reference.force)

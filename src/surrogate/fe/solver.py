"""Newton-Raphson for the co-rotational frame under dead loads, and the structure both solvers share.

`solve_frame` applies nodal dead loads proportionally; `Structure` holds a frame, its sections and
its banded assembler for repeated solves (the contact closing in `press` builds on it).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..geometry import Frame
from ..materials import Material
from .assembly import DOF, BandedAssembler, one_blas_thread
from .beam import ElementState, Sections, element_state, element_stress

__all__ = ["FrameResult", "NewtonOptions", "Structure", "solve_frame"]


@dataclass(frozen=True)
class NewtonOptions:
    """Solver controls.

    Args:
        tol: residual tolerance relative to the load scale.
        max_iter: Newton iterations per increment before a cut-back.
        min_fraction: smallest increment, as a fraction of the total load, before giving up.
        max_rotation_step: cap on a nodal rotation change in one iteration, rad.
        stall_iter: after this many iterations, cut back once the residual stops halving in three.
        line_search: at most this many secant steps along one Newton direction.
    """

    tol: float = 1e-9
    max_iter: int = 30
    min_fraction: float = 1.0 / 512
    max_rotation_step: float = 0.5
    stall_iter: int = 8
    line_search: int = 3


@dataclass(frozen=True)
class FrameResult:
    """Equilibrium of a frame under dead loads.

    Attributes:
        displacements: (n, 3) [ux mm, uy mm, rotation rad].
        reactions: (n, 3) support reactions [N, N, N*mm], zero on free nodes.
        converged: whether the full load was reached.
        iterations: Newton iterations in total.
        stress: (m,) peak fibre stress per element, MPa.
    """

    displacements: np.ndarray
    reactions: np.ndarray
    converged: bool
    iterations: int
    stress: np.ndarray


class Structure:
    """A frame and its material, ready for repeated Newton solves.

    Args:
        frame: the beam frame.
        material: its elastic material.
        fixed: ids of clamped nodes (all three dofs held at zero); frame.base when None.
    """

    def __init__(self, frame: Frame, material: Material, fixed: np.ndarray | None = None) -> None:
        self.frame = frame
        self.material = material
        self.fixed = np.asarray(frame.base if fixed is None else fixed, dtype=int).reshape(-1)
        if self.fixed.size == 0:
            raise ValueError("fixed = []: a frame needs at least one clamped node to be stable")
        if self.fixed.min() < 0 or self.fixed.max() >= len(frame.nodes):
            raise ValueError(f"fixed refers to node ids outside [0, {len(frame.nodes) - 1}]")
        self.sections = Sections.of(
            frame.nodes,
            frame.elements,
            frame.thickness,
            frame.depth,
            material.E,
            material.nu,
            offsets=frame.offsets,
            shear=frame.shear,
            strip=frame.strip,
        )
        elements = np.ascontiguousarray(frame.elements, dtype=np.int64)
        self.asm = _assembler(len(frame.nodes), elements.tobytes(), self.fixed.astype(np.int64).tobytes())
        self._size = float(max(np.ptp(frame.nodes[:, 0]), np.ptp(frame.nodes[:, 1])))  # mm

    @property
    def force_floor(self) -> float:
        """Round-off floor of a residual force, N: axial forces EA * strain lose digits below it."""
        return 100.0 * np.finfo(float).eps * float(np.max(self.sections.EA))

    @property
    def n_nodes(self) -> int:
        return len(self.frame.nodes)

    def elements_at(self, u: np.ndarray) -> ElementState:
        return element_state(self.frame.nodes, self.frame.elements, self.sections, u)

    def internal_force(self, es: ElementState) -> np.ndarray:
        """(3 n,) global internal force vector."""
        return self.asm.vector(es.force)

    def stress(self, es: ElementState) -> np.ndarray:
        return element_stress(es, self.sections)

    def limit_step(self, du: np.ndarray, opts: NewtonOptions) -> float:
        """Scale factor <= 1 that keeps rotation and displacement changes moderate."""
        if not du.size:
            return 1.0
        ux, uy, rot = _largest_changes(du)
        trans, size = max(ux, uy), self._size
        scale = 1.0
        if rot > opts.max_rotation_step:
            scale = opts.max_rotation_step / rot
        if trans > 0.25 * size:
            scale = min(scale, 0.25 * size / trans)
        return scale


@njit(cache=True)
def _largest_changes(du: np.ndarray) -> tuple[float, float, float]:
    """The largest |ux|, |uy| and |rotation| of a (3 n,) change: 1 us, where numpy's reduction over an axis took 9."""
    ux = uy = rot = 0.0
    for i in range(0, du.shape[0], DOF):
        ux, uy, rot = max(ux, abs(du[i])), max(uy, abs(du[i + 1])), max(rot, abs(du[i + 2]))
    return ux, uy, rot


@functools.lru_cache(maxsize=64)
def _assembler(n_nodes: int, elements: bytes, fixed: bytes) -> BandedAssembler:
    """The assembler of one frame topology, shared by its designs: a dataset meets each rib count many
    times, and ordering the equations anew cost 0.35 ms a trace."""
    pairs = np.frombuffer(elements, dtype=np.int64).reshape(-1, 2)
    return BandedAssembler(n_nodes, pairs, np.frombuffer(fixed, dtype=np.int64))


def solve_frame(
    frame: Frame,
    material: Material,
    loads: np.ndarray,
    *,
    fixed: np.ndarray | None = None,
    steps: int = 10,
    options: NewtonOptions | None = None,
) -> FrameResult:
    """Static equilibrium under proportional nodal dead loads.

    Args:
        frame: the beam frame.
        material: elastic material (E used).
        loads: (n, 3) nodal [Fx N, Fy N, M N*mm], applied in `steps` equal increments (each cut in
            half on non-convergence).
        fixed: clamped node ids; frame.base when None.
        steps: number of load increments, >= 1.
        options: Newton controls.
    Returns:
        FrameResult; converged is False when even the smallest increment failed.
    """
    opts = options or NewtonOptions()
    loads = np.asarray(loads, dtype=float)
    n = len(frame.nodes)
    if loads.shape != (n, DOF):
        raise ValueError(f"loads of shape {loads.shape}: expected ({n}, 3) [Fx, Fy, M] per node")
    if not np.all(np.isfinite(loads)):
        raise ValueError("loads contain NaN or infinite values")
    if not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ValueError(f"steps = {steps!r}: must be an integer >= 1")
    st = Structure(frame, material, fixed)
    asm = st.asm
    f_ext = asm.to_equations(loads.reshape(-1))
    tolerance = max(opts.tol * float(np.linalg.norm(f_ext)), st.force_floor)

    with one_blas_thread():
        u, lam, iterations, converged = _increments(st, f_ext, tolerance, steps, opts)
    es = st.elements_at(u.reshape(n, DOF))
    fint = st.internal_force(es).reshape(n, DOF)
    reactions = np.zeros((n, DOF))
    reactions[st.fixed] = fint[st.fixed] - lam * loads[st.fixed]
    return FrameResult(u.reshape(n, DOF), reactions, converged, iterations, st.stress(es))


def _increments(
    st: Structure, f_ext: np.ndarray, tolerance: float, steps: int, opts: NewtonOptions
) -> tuple[np.ndarray, float, int, bool]:
    """Load increments with cut-back towards f_ext (n_eq,): (u (3 n,), load factor reached, iterations, converged)."""
    asm, n = st.asm, st.n_nodes
    u = np.zeros(DOF * n)
    lam, dlam = 0.0, 1.0 / steps
    iterations = 0
    while lam < 1.0 - 1e-12:
        target = min(1.0, lam + dlam)
        trial = u.copy()
        ok = False
        for it in range(opts.max_iter):
            es = st.elements_at(trial.reshape(n, DOF))
            internal, band = asm.internal(es.stiffness, es.force)
            residual = internal - target * f_ext
            iterations += 1
            if np.linalg.norm(residual) <= tolerance:
                ok = True
                break
            du = asm.solve(band, -residual)
            if not np.all(np.isfinite(du)):
                break
            du_global = asm.to_global(du)
            trial += st.limit_step(du_global, opts) * du_global
        if ok:
            u, lam = trial, target
            if it <= 4:
                dlam = min(2.0 * dlam, 1.0)
        else:
            dlam /= 2.0
            if dlam < opts.min_fraction:
                return u, lam, iterations, False
    return u, lam, iterations, True

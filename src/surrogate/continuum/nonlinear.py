"""Geometrically nonlinear plane continuum: St Venant-Kirchhoff, total Lagrangian, Newton.

Green strain E = (F^T F - I) / 2 and second Piola-Kirchhoff stress S = lambda tr(E) I + 2 mu E
with the 2D Lamé parameters (plane_lame), on the undeformed mesh. The load is dead (fixed size
and direction), raised in steps with cut-back; each step's Newton residual history is kept so
that quadratic convergence can be checked.
"""

from __future__ import annotations

import logging

import numpy as np
from scipy.sparse import spmatrix
from skfem import Basis, BilinearForm, LinearForm, MeshTri
from skfem.helpers import grad

from ..geometry import FingerGeometry, FinRayDesign
from ..materials import Material
from .linear import (
    ContinuumResult,
    basis_of,
    clamped,
    patch_load,
    plane_lame,
    pushed_finger,
    read_flank,
    solve_sparse,
)

log = logging.getLogger(__name__)

__all__ = ["internal_force", "tangent_stiffness", "solve_nonlinear", "finger_nonlinear"]


def _kinematics(basis: Basis, u: np.ndarray, lam: float, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """Deformation gradient F and 2nd Piola-Kirchhoff stress S (MPa), each (2, 2, cells, points)."""
    G = basis.interpolate(u).grad
    eye = np.eye(2)[:, :, None, None]
    F = G + eye
    E = 0.5 * (np.einsum("ki...,kj...->ij...", F, F) - eye)
    S = 2 * mu * E + lam * (E[0, 0] + E[1, 1]) * eye
    return F, S


def internal_force(basis: Basis, u: np.ndarray, lam: float, mu: float, depth: float) -> np.ndarray:
    """Internal force vector (N) at displacement u: depth * integral P : grad(v), P = F S."""
    F, S = _kinematics(basis, u, lam, mu)
    P = np.einsum("ik...,kj...->ij...", F, S)
    return LinearForm(lambda v, _: depth * np.einsum("ij...,ij...->...", P, grad(v))).assemble(basis)


def tangent_stiffness(basis: Basis, u: np.ndarray, lam: float, mu: float, depth: float) -> spmatrix:
    """Sparse tangent (N/mm) at u: the derivative of internal_force, depth * grad(du) : A : grad(v).

    dP_iJ = A_iJkL d(grad u)_kL with A_iJkL = delta_ik S_JL + F_iM C_MJNL F_kN and the 2D elasticity
    tensor C = lam I x I + 2 mu I_sym; built once per assembly, so each pair of shape functions
    costs one contraction.
    """
    F, S = _kinematics(basis, u, lam, mu)
    eye = np.eye(2)
    FFt = np.einsum("im...,km...->ik...", F, F)
    A = (
        np.einsum("ik,jl...->ijkl...", eye, S)
        + lam * np.einsum("ij...,kl...->ijkl...", F, F)
        + mu * np.einsum("ik...,jl->ijkl...", FFt, eye)
        + mu * np.einsum("il...,kj...->ijkl...", F, F)
    )
    return BilinearForm(lambda du, v, _: depth * np.einsum("ijkl...,kl...,ij...->...", A, grad(du), grad(v))).assemble(
        basis
    )


def solve_nonlinear(
    mesh: MeshTri,
    material: Material,
    depth: float,
    force: np.ndarray,
    *,
    state: str = "stress",
    steps: int = 4,
    tol: float = 1e-8,
    max_iter: int = 15,
    stall_iter: int = 6,
    min_fraction: float = 1.0 / 256,
) -> tuple[Basis, np.ndarray, list[list[float]]]:
    """Equilibrium of the clamped region under a dead patch force (2,) N, raised in steps.

    Args:
        mesh: with boundaries "base" (clamped) and "load" (the patch).
        material, depth: E, nu and the out-of-plane depth b, mm.
        force: total force (2,), N.
        state: "stress" or "strain" (plane_lame).
        steps: initial number of load increments, >= 1 (grown after easy steps, halved after failed ones).
        tol: converged when the residual norm is below tol * |load vector|, or when a Newton
            correction is below 1e-10 of the displacement (the residual is then at its round-off floor).
        max_iter: Newton iterations per step before it is cut.
        stall_iter: after this many iterations, cut the step as soon as the residual stops falling.
        min_fraction: smallest increment as a fraction of the load before giving up.
    Returns:
        basis, dof vector u (mm), and per converged step the residual norms (N) of its iterates.
    Raises:
        RuntimeError when even the smallest increment fails.
    """
    if not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ValueError(f"steps = {steps!r}: must be an integer >= 1")
    basis = basis_of(mesh)
    lam, mu = plane_lame(material, state)
    f_ext = patch_load(basis, force)
    fixed = clamped(basis)
    free = np.setdiff1d(np.arange(basis.N), fixed)
    scale = float(np.linalg.norm(f_ext))
    u, u_prev = np.zeros(basis.N), np.zeros(basis.N)
    level, last_step, dlam = 0.0, 0.0, 1.0 / steps
    history: list[list[float]] = []
    while level < 1.0 - 1e-12:
        target = min(1.0, level + dlam)
        # Secant predictor from the last two equilibria: its residual is large (stretch from the
        # linearised rotation) but it lies closer to the answer than the last equilibrium does.
        trial = u + (target - level) / last_step * (u - u_prev) if last_step > 0 else u.copy()
        norms: list[float] = []
        ok = False
        for it in range(max_iter):
            residual = internal_force(basis, trial, lam, mu, depth) - target * f_ext
            norms.append(float(np.linalg.norm(residual[free])))
            log.debug("lambda %.4f  |R| %.3e", target, norms[-1])
            if norms[-1] <= tol * scale:
                ok = True
                break
            if it >= stall_iter and norms[-1] >= norms[-2]:
                break  # not converging from here: a smaller step is cheaper than more iterations
            du = solve_sparse(tangent_stiffness(basis, trial, lam, mu, depth), -residual, fixed)
            trial = trial + du
            if not np.all(np.isfinite(trial)):
                break
            if np.max(np.abs(du)) <= 1e-10 * np.max(np.abs(trial)):
                ok = True
                break
        if ok:
            u_prev, u, last_step, level = u, trial, target - level, target
            history.append(norms)
            if len(norms) <= 6:
                dlam = min(2 * dlam, 1.0)
        else:
            dlam /= 2
            if dlam < min_fraction:
                raise RuntimeError(f"Newton did not converge beyond {level:.4g} of the load {force} N")
    return basis, u, history


def finger_nonlinear(
    design: FinRayDesign,
    geometry: FingerGeometry | None = None,
    material: Material | None = None,
    *,
    force: float = 1.0,
    y_load: float | None = None,
    heights: np.ndarray | None = None,
    across: float = 3.0,
    state: str = "stress",
    steps: int = 4,
) -> ContinuumResult:
    """The finger pushed along -x by a dead force at a front-flank patch, large deflections.

    Args as finger_linear; steps: initial load increments (solve_nonlinear).
    """
    g, mat, yc, mesh = pushed_finger(design, geometry, material, force, y_load, across)
    basis, u, history = solve_nonlinear(mesh, mat, g.b, np.array([-force, 0.0]), state=state, steps=steps)
    return read_flank(basis, u, design, g, heights, yc, force, tuple(tuple(h) for h in history))

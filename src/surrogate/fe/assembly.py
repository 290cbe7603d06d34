"""Assembly of element matrices into banded storage over the free dofs, and its solve.

Nodes are renumbered by reverse Cuthill-McKee so that a fin-ray frame of a few hundred nodes has a
half bandwidth of a few dozen dofs: a banded Cholesky then costs far less than a dense or general sparse solve.
"""

from __future__ import annotations

import contextlib
import functools

import numpy as np
from numba import njit
from scipy.linalg import LinAlgError, lapack
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import reverse_cuthill_mckee
from threadpoolctl import ThreadpoolController

__all__ = ["BandedAssembler", "one_blas_thread"]

DOF = 3  # ux, uy, rotation


@functools.cache
def _blas_pools() -> ThreadpoolController:
    return ThreadpoolController()  # inspecting the loaded libraries takes a few hundred microseconds: once


def one_blas_thread() -> contextlib.AbstractContextManager:
    """A context in which BLAS and LAPACK run on one thread.

    The banded Cholesky of a few hundred equations is several times slower threaded than serial
    (OpenBLAS splits its small block updates over threads): measured 416 us against 47 us on
    414 equations, half bandwidth 23.
    """
    return _blas_pools().limit(limits=1, user_api="blas")


class BandedAssembler:
    """Maps global dofs to equations and scatters symmetric matrices into LAPACK's (upper, bw) band storage.

    Args:
        n_nodes: number of nodes n.
        elements: (m, 2) node ids.
        fixed_nodes: ids of nodes whose three dofs are held at zero.
    """

    def __init__(self, n_nodes: int, elements: np.ndarray, fixed_nodes: np.ndarray) -> None:
        self.n_nodes = n_nodes
        graph = coo_matrix(
            (
                np.ones(2 * len(elements)),
                (np.r_[elements[:, 0], elements[:, 1]], np.r_[elements[:, 1], elements[:, 0]]),
            ),
            shape=(n_nodes, n_nodes),
        ).tocsr()
        order = reverse_cuthill_mckee(graph, symmetric_mode=True)
        fixed = np.zeros(n_nodes, dtype=bool)
        fixed[np.asarray(fixed_nodes, dtype=int)] = True
        # Equation number of each global dof, -1 where fixed.
        eq = -np.ones((n_nodes, DOF), dtype=np.int64)
        free_order = order[~fixed[order]]
        eq[free_order] = np.arange(len(free_order) * DOF).reshape(-1, DOF)
        self.eq = eq.reshape(-1)
        self.n_eq = len(free_order) * DOF
        self.free_dofs = np.flatnonzero(self.eq >= 0)
        self.free_dofs = self.free_dofs[np.argsort(self.eq[self.free_dofs])]  # dof of each equation

        edofs = (DOF * elements[:, :, None] + np.arange(DOF)).reshape(len(elements), 2 * DOF)
        self.element_dofs = edofs
        self._element_eqs = np.ascontiguousarray(self.eq[edofs])  # (m, 6) equation of each element dof, -1 fixed
        eqs = self._element_eqs
        spans = eqs.max(axis=1) - np.where(eqs >= 0, eqs, self.n_eq).min(axis=1)  # < 0: no free dof
        self.bw = max(int(spans.max(initial=0)), 0)  # the widest spread of one element's free equations

    def matrix(self, ke: np.ndarray) -> np.ndarray:
        """Band storage of the sum of (m, 6, 6) symmetric element matrices over the free dofs.

        Returns:
            (bw + 1, n_eq) Fortran-ordered array in LAPACK's pbsv layout (the upper triangle:
            A[i, j], i <= j, at row bw + i - j of column j), for `solve`.
        """
        return self.system(ke, np.zeros(ke.shape[:2]), _NO_IDS, _NO_LOADS)[1]

    def internal(self, ke: np.ndarray, fe: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The (n_eq,) sum of (m, 6) element forces and the band of their (m, 6, 6) tangents, in one
        pass (`system` with no extra loads)."""
        residual, band, _ = self.system(ke, fe, _NO_IDS, _NO_LOADS)
        return residual, band

    def system(
        self, ke: np.ndarray, fe: np.ndarray, ids: np.ndarray, extra: tuple[np.ndarray, np.ndarray, np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The residual, band and coupling of elements plus loads on some of them, in one pass.

        Args:
            ke, fe: (m, 6, 6) tangents and (m, 6) internal forces of all elements.
            ids: (k,) element rows that carry extra loads (the contact's).
            extra: their (k, 6, 6) tangents, (k, 6) forces (subtracted from the internal ones)
                and (k, 6) couplings.
        Returns:
            (residual (n_eq,), band as `matrix`, coupling (n_eq,)), in equation order.
        """
        residual, band, coupling = _system(self._element_eqs, ke, fe, ids, *extra, self.bw, self.n_eq)
        return residual, band.T, coupling

    def vector(self, fe: np.ndarray, element_ids: np.ndarray | None = None) -> np.ndarray:
        """(3 n,) global vector summed from (m, 6) element vectors, or (k, 6) on element_ids."""
        dofs = self.element_dofs if element_ids is None else self.element_dofs[element_ids]
        return np.bincount(dofs.reshape(-1), weights=fe.reshape(-1), minlength=DOF * self.n_nodes)

    def solve(self, band: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """Solve K x = rhs for (n_eq,) or (n_eq, k) right-hand sides in equation order.

        A banded Cholesky factorisation (a quarter of the work of a banded LU); where K is not
        positive definite (past a bifurcation, or a contact that softens the flank), the LU with
        pivoting instead. `band` (from `matrix`) is left as it was. Raises LinAlgError when K is
        singular. Run it under `one_blas_thread`: a threaded factorisation of this size is
        several times slower than a serial one.
        """
        _, x, info = lapack.dpbsv(band, rhs, lower=0, overwrite_ab=0, overwrite_b=0)
        if info == 0:
            return x
        _, _, x, info = lapack.dgbsv(self.bw, self.bw, self._general(band), rhs, overwrite_ab=1, overwrite_b=0)
        if info > 0:
            raise LinAlgError(f"singular stiffness matrix (zero pivot at equation {info})")
        return x

    def _general(self, band: np.ndarray) -> np.ndarray:
        """The (3 bw + 1, n_eq) gbsv layout of an upper (bw + 1, n_eq) pbsv band: row 2 bw + i - j holds A[i, j]."""
        bw, n = self.bw, self.n_eq
        general = np.zeros((3 * bw + 1, n), order="F")
        general[bw : 2 * bw + 1] = band  # the diagonal and above
        for k in range(1, bw + 1):
            general[2 * bw + k, : n - k] = band[bw - k, k:]  # A[j + k, j] = A[j, j + k]
        return general

    def to_equations(self, global_vector: np.ndarray) -> np.ndarray:
        """(n_eq, ...) entries of a (3 n, ...) global vector, in equation order."""
        return global_vector[self.free_dofs]

    def to_global(self, eq_vector: np.ndarray) -> np.ndarray:
        """(3 n,) global vector with eq_vector on the free dofs and zero elsewhere."""
        out = np.zeros(DOF * self.n_nodes)
        out[self.free_dofs] = eq_vector
        return out


_NO_IDS = np.zeros(0, dtype=np.int64)
_NO_LOADS = (np.zeros((0, 6, 6)), np.zeros((0, 6)), np.zeros((0, 6)))


@njit(cache=True)
def _system(
    eqs: np.ndarray,
    ke: np.ndarray,
    fe: np.ndarray,
    ids: np.ndarray,
    extra_k: np.ndarray,
    extra_f: np.ndarray,
    extra_c: np.ndarray,
    bw: int,
    n_eq: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """BandedAssembler.system: the band comes back transposed, (n_eq, bw + 1) with row j holding column j."""
    band = np.zeros((n_eq, bw + 1))
    residual, coupling = np.zeros(n_eq), np.zeros(n_eq)
    for e in range(ke.shape[0]):
        _scatter(band, residual, eqs[e], ke[e], fe[e], 1.0, bw)
    for j in range(ids.shape[0]):
        _scatter(band, residual, eqs[ids[j]], extra_k[j], extra_f[j], -1.0, bw)
        for a in range(6):
            if eqs[ids[j], a] >= 0:
                coupling[eqs[ids[j], a]] += extra_c[j, a]
    return residual, band, coupling


@njit(cache=True)
def _scatter(
    band: np.ndarray, vector: np.ndarray, eq: np.ndarray, k: np.ndarray, f: np.ndarray, sign: float, bw: int
) -> None:
    """Add one element's (6, 6) matrix k to the transposed upper band and sign * f (6,) to vector, in place."""
    for a in range(6):
        row = eq[a]
        if row < 0:
            continue
        vector[row] += sign * f[a]
        for b in range(6):
            col = eq[b]
            if col >= row:
                band[col, bw + row - col] += k[a, b]

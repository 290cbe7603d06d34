"""Assembly of element matrices into banded storage over the free dofs, and its solve.

Nodes are renumbered by reverse Cuthill-McKee so that a fin-ray frame of a few hundred nodes has a
half bandwidth of a few dozen dofs: a banded LU then costs far less than a dense or general sparse one.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import LinAlgError, lapack
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import reverse_cuthill_mckee

__all__ = ["BandedAssembler"]

DOF = 3  # ux, uy, rotation


class BandedAssembler:
    """Maps global dofs to equations and scatters matrices into LAPACK (l = u = bw) band storage.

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
        rows = self.eq[edofs][:, :, None].repeat(2 * DOF, axis=2)
        cols = self.eq[edofs][:, None, :].repeat(2 * DOF, axis=1)
        keep = (rows >= 0) & (cols >= 0)
        self.bw = int(np.max(np.abs(rows - cols)[keep])) if keep.any() else 0
        self._element_keep = keep.reshape(-1)
        self._element_index = self._band_index(
            rows.reshape(-1)[self._element_keep], cols.reshape(-1)[self._element_keep]
        )

    def _band_index(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        # LAPACK gbsv layout: row 2 bw + i - j holds A[i, j]; the top bw rows are LU workspace.
        return (2 * self.bw + rows - cols) * self.n_eq + cols

    @property
    def band_shape(self) -> tuple[int, int]:
        return (3 * self.bw + 1, self.n_eq)

    def matrix(self, ke: np.ndarray) -> np.ndarray:
        """Band storage of the sum of (m, 6, 6) element matrices over the free dofs.

        Returns:
            (3 bw + 1, n_eq) array in LAPACK's gbsv layout, for `solve`.
        """
        size = self.band_shape[0] * self.n_eq
        values = ke.reshape(-1)[self._element_keep]
        return np.bincount(self._element_index, weights=values, minlength=size).reshape(self.band_shape)

    def vector(self, fe: np.ndarray, element_ids: np.ndarray | None = None) -> np.ndarray:
        """(3 n,) global vector summed from (m, 6) element vectors, or (k, 6) on element_ids."""
        dofs = self.element_dofs if element_ids is None else self.element_dofs[element_ids]
        return np.bincount(dofs.reshape(-1), weights=fe.reshape(-1), minlength=DOF * self.n_nodes)

    def solve(self, band: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """Solve K x = rhs for (n_eq,) or (n_eq, k) right-hand sides in equation order.

        `band` is overwritten by its LU factors. Raises LinAlgError when K is singular.
        """
        _, _, x, info = lapack.dgbsv(self.bw, self.bw, band, rhs, overwrite_ab=1, overwrite_b=0)
        if info > 0:
            raise LinAlgError(f"singular stiffness matrix (zero pivot at equation {info})")
        return x

    def to_equations(self, global_vector: np.ndarray) -> np.ndarray:
        """(n_eq, ...) entries of a (3 n, ...) global vector, in equation order."""
        return global_vector[self.free_dofs]

    def to_global(self, eq_vector: np.ndarray) -> np.ndarray:
        """(3 n,) global vector with eq_vector on the free dofs and zero elsewhere."""
        out = np.zeros(DOF * self.n_nodes)
        out[self.free_dofs] = eq_vector
        return out

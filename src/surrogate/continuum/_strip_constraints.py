"""The quarter strip's symmetry and end-face constraints, u = T q + g, for `strip`."""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from ._strip_mesh import StripMesh


class _Constraints:
    """u = T q + g: the symmetry planes and the end face on its plane n(theta) . x = d, d free.

    q holds the free components of the other nodes, then the end face's motion along
    m = e_y x n (in its plane): each end node's own slide ("plane") or one slide of the whole,
    undeformed face ("rigid": x . m = Z + c, c free), then the offset d. The body could still slide
    along z as a whole, so one node of the mid-length section keeps u_z = 0; its reaction is zero
    by the mid-length symmetry (checked).
    """

    def __init__(self, m: StripMesh, end: str):
        if end not in ("plane", "rigid"):
            raise ValueError(f"end = {end!r}: must be 'plane' or 'rigid'")
        X = m.X
        tol = 1e-9 * m.half_length
        self.n3 = 3 * X.shape[0]
        self.mid = np.flatnonzero(np.abs(X[:, 0]) < tol)
        self.end_nodes = np.flatnonzero(np.abs(X[:, 0] - m.half_length) < tol)
        fixed = np.zeros(self.n3, bool)
        fixed[3 * self.mid] = True
        fixed[3 * np.flatnonzero(np.abs(X[:, 1]) < tol) + 1] = True
        cand = self.mid[np.abs(X[self.mid, 1]) < tol]
        self.pin = int(cand[np.argmin(np.abs(X[cand, 2]))])
        fixed[3 * self.pin + 2] = True
        fixed[3 * self.end_nodes] = True  # x and z of the end nodes: the slides and d
        fixed[3 * self.end_nodes + 2] = True
        self.free = np.flatnonzero(~fixed)
        self.end = end
        self.X = X

    @staticmethod
    def frame(theta: float) -> tuple[np.ndarray, np.ndarray]:
        """End-face normal n and in-face direction m (3,) at end rotation theta."""
        c, s = math.cos(theta), math.sin(theta)
        return np.array([c, 0.0, s]), np.array([-s, 0.0, c])

    def build(self, theta: float) -> tuple[sp.csr_matrix, np.ndarray]:
        """T (3n, nq) and g (3n,) mm at end rotation theta."""
        n, mv = self.frame(theta)
        Xe = self.X[self.end_nodes]
        ne, nf = self.end_nodes.size, self.free.size
        slides = ne if self.end == "plane" else 1
        rows, cols, vals = [self.free], [np.arange(nf)], [np.ones(nf)]
        for k in (0, 2):
            rows += [3 * self.end_nodes + k, 3 * self.end_nodes + k]
            cols += [nf + np.arange(ne) % slides, np.full(ne, nf + slides)]
            vals += [np.full(ne, mv[k]), np.full(ne, n[k])]
        T = sp.csr_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(self.n3, nf + slides + 1)
        )
        g = np.zeros((self.X.shape[0], 3))
        ge = -(Xe @ n)[:, None] * n  # so that x . n = d
        if self.end == "rigid":
            ge += (Xe[:, 2] - Xe @ mv)[:, None] * mv  # so that x . m = Z + c
        g[self.end_nodes] = ge
        return T, g.ravel()

    def project(self, u: np.ndarray, theta: float) -> np.ndarray:
        """q of the constrained field nearest to u (mm) at end rotation theta."""
        n, mv = self.frame(theta)
        xe = self.X[self.end_nodes] + u.reshape(-1, 3)[self.end_nodes]
        slide = xe @ mv - (self.X[self.end_nodes] @ mv if self.end == "plane" else 0.0)
        if self.end == "rigid":
            slide = [np.mean(slide - self.X[self.end_nodes, 2])]
        return np.concatenate([u[self.free], slide, [np.mean(xe @ n)]])

"""The kinematics of the bent strip: the plane-section circle map and turns about the y axis."""

from __future__ import annotations

import numpy as np

__all__ = ["bent_map"]


def bent_map(X: np.ndarray, kappa: float) -> np.ndarray:
    """(n, 3) positions, mm, of reference points X (n, 3) bent to a circle of curvature kappa (1/mm).

    Sections X = const turn by kappa X about the line x = 0, z = 1/kappa; fibres keep their
    distance from it (the inextensible-plane-section state, anticlastic effects left out).
    """
    x = X.copy()
    if kappa == 0.0:
        return x
    r = 1.0 / kappa - X[:, 2]
    x[:, 0] = r * np.sin(kappa * X[:, 0])
    x[:, 2] = 1.0 / kappa - r * np.cos(kappa * X[:, 0])
    return x


def _rotate_xz(v: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(n, 3) vectors v turned by angle (n,) rad about y, in the sense that takes e_x towards e_z."""
    c, s = np.cos(angle), np.sin(angle)
    out = v.copy()
    out[:, 0] = c * v[:, 0] - s * v[:, 2]
    out[:, 2] = s * v[:, 0] + c * v[:, 2]
    return out

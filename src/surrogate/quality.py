"""Grasp quality: the winding number of the deformed finger around the object (paper Eqs. 2-3),
and the over-shot rules that set it to zero (paper Fig. 8)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import finite_number

__all__ = [
    "winding_number",
    "winding_number_eq2",
    "grasp_quality",
    "OvershotRules",
    "overshot_reason",
    "self_intersects",
]


def _curve(curve: np.ndarray) -> np.ndarray:
    c = np.asarray(curve, dtype=float)
    if c.ndim != 2 or c.shape[1] != 2 or len(c) < 2:
        raise ValueError(f"curve of shape {c.shape}: expected (n, 2) with n >= 2")
    if not np.all(np.isfinite(c)):
        raise ValueError("curve contains NaN or infinite coordinates")
    return c


def _point(point: np.ndarray) -> np.ndarray:
    p = np.asarray(point, dtype=float)
    if p.shape != (2,):
        raise ValueError(f"point of shape {p.shape}: expected (2,)")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"point = {p.tolist()}: must be finite")
    return p


def winding_number(curve: np.ndarray, point: np.ndarray) -> float:
    """Winding number of an open polyline around a point (Hormann & Agathos 2001).

    The sum of the signed angles that each segment subtends at the point, over 2 pi; each angle is
    atan2(cross, dot), which stays exact where Eq. 2's arctan form divides by zero.

    Args:
        curve: (n, 2) polyline p_0..p_{n-1}, mm (close it by repeating p_0 for a loop).
        point: (2,) the centre, mm.
    Returns:
        w; +1 for a counter-clockwise loop around the point, -1 clockwise.
    Raises:
        ValueError: when the point lies on the curve, where w is undefined.
    """
    c = _curve(curve) - _point(point)
    a, b = c[:-1], c[1:]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = np.einsum("ij,ij->i", a, b)
    scale = np.max(np.abs(c))
    seg = np.linalg.norm(b - a, axis=1)
    # On a segment: collinear (cross ~ 0) with the point between its ends (dot <= 0).
    on = (np.abs(cross) <= 1e-12 * max(scale, 1.0) * np.maximum(seg, 1e-300)) & (dot <= 0.0)
    if np.any(np.linalg.norm(c, axis=1) <= 1e-12 * max(scale, 1.0)) or np.any(on):
        raise ValueError(
            f"point = {np.asarray(point).tolist()} lies on the curve: the winding number is undefined there"
        )
    return float(np.sum(np.arctan2(cross, dot)) / (2.0 * math.pi))


def winding_number_eq2(curve: np.ndarray, point: np.ndarray) -> float:
    """The paper's Eq. 2 verbatim (arctan form); singular where a segment is collinear with the point."""
    c = _curve(curve) - _point(point)
    p, q = c[:-1], c[1:]
    D = p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]
    return float(
        np.sum(np.arctan(np.einsum("ij,ij->i", q, q - p) / D) + np.arctan(np.einsum("ij,ij->i", p, p - q) / D))
        / (2.0 * math.pi)
    )


def grasp_quality(w_left: float, w_right: float | None = None) -> float:
    """Paper Eq. 3: w_G = |w_l| + |w_r|; with one finger given, the symmetric grasp 2 |w_l|."""
    return abs(w_left) + abs(w_left if w_right is None else w_right)


@dataclass(frozen=True)
class OvershotRules:
    """When a grasp counts as over-shot (quality 0).

    Args:
        safety_factor: allowed stress = yield_strength / safety_factor, >= 1.
        check_self_intersection: reject a front flank that crosses a rib or the back flank.
    """

    safety_factor: float = 1.0
    check_self_intersection: bool = True

    def __post_init__(self) -> None:
        if not (finite_number(self.safety_factor) and self.safety_factor >= 1.0):
            raise ValueError(f"safety_factor = {self.safety_factor!r}: must be a finite number >= 1")


def overshot_reason(max_stress: float, yield_strength: float, intersects: bool, rules: OvershotRules) -> str:
    """'' when the grasp is acceptable, else why it is over-shot."""
    allowed = yield_strength / rules.safety_factor
    if max_stress > allowed:
        return f"max stress {max_stress:.3g} MPa > yield / safety factor = {allowed:.3g} MPa"
    if rules.check_self_intersection and intersects:
        return "the front flank crosses a rib or the back flank"
    return ""


def self_intersects(points: np.ndarray, elements: np.ndarray, front_elements: np.ndarray) -> bool:
    """Whether any front-flank segment properly crosses a segment of another member.

    Args:
        points: (n, 2) deformed node positions, mm.
        elements: (m, 2) node ids.
        front_elements: (k,) ids of the front-flank elements.
    """
    mask = np.zeros(len(elements), dtype=bool)
    mask[front_elements] = True
    fa, fb = points[elements[mask, 0]], points[elements[mask, 1]]
    oa, ob = points[elements[~mask, 0]], points[elements[~mask, 1]]
    if len(oa) == 0:
        return False
    shares = (elements[mask][:, None, :, None] == elements[~mask][None, :, None, :]).any(axis=(2, 3))

    def orient(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])

    A, B = fa[:, None, :], fb[:, None, :]
    C, D = oa[None, :, :], ob[None, :, :]
    d1, d2 = orient(C, D, A), orient(C, D, B)
    d3, d4 = orient(A, B, C), orient(A, B, D)
    crosses = (d1 * d2 < 0) & (d3 * d4 < 0) & ~shares
    return bool(np.any(crosses))

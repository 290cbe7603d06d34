"""Superquadric objects (paper Eq. 1): validation, grasp-plane contour and exact signed distance.

An object lives in its own frame, centred at the origin, with a1 along the gripper's closing
direction x and a2 along the finger y. The grasp plane is z = 0, where the cross-section is the
superellipse |x/a1|^(2/e2) + |y/a2|^(2/e2) = 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["Superquadric", "ContourDistance"]

_N_COARSE = 1024  # polyline vertices that seed the exact closest-point search
_N_POLISH = 6  # Gauss-Newton steps on the contour's polar angle


def _check_positive(name: str, value: float) -> float:
    if not isinstance(value, (int, float, np.floating, np.integer)) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} = {value!r} mm: must be a finite number > 0")
    return float(value)


def _check_exponent(name: str, value: float) -> float:
    if not isinstance(value, (int, float, np.floating, np.integer)) or not math.isfinite(value) or not 0 < value <= 2:
        raise ValueError(f"{name} = {value!r}: superquadric exponent must be in (0, 2]")
    return float(value)


@dataclass(frozen=True)
class ContourDistance:
    """Closest points on the grasp-plane contour for a batch of query points.

    Attributes:
        distance: (n,) signed distance, mm; positive outside the object.
        closest: (n, 2) closest contour points in the object frame, mm.
        normal: (n, 2) unit outward contour normals at the closest points.
        curvature: (n,) contour curvature at the closest points, 1/mm (positive: convex).
    """

    distance: np.ndarray
    closest: np.ndarray
    normal: np.ndarray
    curvature: np.ndarray


@dataclass(frozen=True)
class Superquadric:
    """A superquadric (paper Eq. 1); only a1, a2 and e2 shape the grasp plane z = 0.

    Args:
        a1: half-size along the closing direction x, mm.
        a2: half-size along the finger y, mm.
        e2: grasp-plane exponent in (0, 2]: 1 ellipse, -> 0 box, 2 diamond.
        e1: out-of-plane exponent in (0, 2] (kept for the 3D inside-outside function).
        a3: half-size along z, mm; None when only the grasp plane is known.
    """

    a1: float
    a2: float
    e2: float
    e1: float = 1.0
    a3: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "a1", _check_positive("a1", self.a1))
        object.__setattr__(self, "a2", _check_positive("a2", self.a2))
        object.__setattr__(self, "e2", _check_exponent("e2", self.e2))
        object.__setattr__(self, "e1", _check_exponent("e1", self.e1))
        if self.a3 is not None:
            object.__setattr__(self, "a3", _check_positive("a3", self.a3))

    # ---- the shape ---------------------------------------------------------------------------
    def inside_outside(self, points: np.ndarray) -> np.ndarray:
        """Paper Eq. 1: < 1 inside, 1 on the surface, > 1 outside.

        Args:
            points: (n, 2) grasp-plane or (n, 3) points in the object frame, mm.
        Returns:
            (n,) values of the inside-outside function.
        """
        p = _as_points(points, allowed=(2, 3))
        q = 2.0 / self.e2
        planar = np.abs(p[:, 0] / self.a1) ** q + np.abs(p[:, 1] / self.a2) ** q
        if p.shape[1] == 2:
            return planar
        if self.a3 is None:
            raise ValueError("a3 = None: 3D points need the half-size a3 > 0 mm")
        return planar ** (self.e2 / self.e1) + np.abs(p[:, 2] / self.a3) ** (2.0 / self.e1)

    def radius(self, phi: np.ndarray) -> np.ndarray:
        """Polar radius r(phi) of the contour, mm, for polar angles phi (rad)."""
        r, _ = self._radius_and_slope(np.asarray(phi, dtype=float))
        return r

    def contour(self, n: int = 256) -> np.ndarray:
        """(n, 2) contour points, mm, counter-clockwise, roughly equally spaced in arc length."""
        if n < 3:
            raise ValueError(f"n = {n}: a contour needs at least 3 points")
        return self._resample(n)

    @property
    def area(self) -> float:
        """Grasp-plane area, mm^2 (closed form with the gamma function)."""
        e = self.e2
        return 4.0 * self.a1 * self.a2 * math.gamma(1 + e / 2) ** 2 / math.gamma(1 + e)

    # ---- exact signed distance ---------------------------------------------------------------
    def signed_distance(self, points: np.ndarray) -> ContourDistance:
        """Exact signed distance from grasp-plane points to the contour.

        A polyline of the contour seeds each point's closest polar angle; Gauss-Newton steps on
        the smooth polar form then make it exact to round-off.

        Args:
            points: (n, 2) points in the object frame, mm.
        Returns:
            ContourDistance with (n,) distances (positive outside), closest points and normals.
        """
        p = _as_points(points, allowed=(2,))
        _, idx = self._tree.query(p)
        phi = self._coarse_phi[idx]
        step_cap = 4.0 * math.pi / _N_COARSE
        for _ in range(_N_POLISH):
            c, dc = self._point_and_tangent(phi)
            step = -np.einsum("ij,ij->i", c - p, dc) / np.maximum(np.einsum("ij,ij->i", dc, dc), 1e-300)
            phi = phi + np.clip(step, -step_cap, step_cap)
        c, dc = self._point_and_tangent(phi)
        diff = p - c
        dist = np.hypot(diff[:, 0], diff[:, 1])
        tangent = dc / np.linalg.norm(dc, axis=1, keepdims=True)
        normal = np.column_stack([tangent[:, 1], -tangent[:, 0]])  # CCW contour: right-hand = outward
        sign = np.where(np.einsum("ij,ij->i", diff, normal) < 0.0, -1.0, 1.0)
        # Curvature from a central difference of the tangent: exact enough for a Newton tangent.
        h = 1e-6
        ddc = (self._point_and_tangent(phi + h)[1] - self._point_and_tangent(phi - h)[1]) / (2 * h)
        speed = np.linalg.norm(dc, axis=1)
        curvature = (dc[:, 0] * ddc[:, 1] - dc[:, 1] * ddc[:, 0]) / speed**3
        return ContourDistance(distance=sign * dist, closest=c, normal=normal, curvature=curvature)

    # ---- internals ---------------------------------------------------------------------------
    def _radius_and_slope(self, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = 2.0 / self.e2
        cx, sy = np.cos(phi) / self.a1, np.sin(phi) / self.a2
        ax, ay = np.abs(cx), np.abs(sy)
        s = ax**q + ay**q
        # ds/dphi; |u|^(q-1) sign(u) is the derivative of |u|^q / q, finite since q >= 1
        ds = q * (ax ** (q - 1) * np.sign(cx) * (-np.sin(phi) / self.a1) + ay ** (q - 1) * np.sign(sy) * (np.cos(phi) / self.a2))
        r = s ** (-1.0 / q)
        dr = -(1.0 / q) * s ** (-1.0 / q - 1.0) * ds
        return r, dr

    def _point_and_tangent(self, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r, dr = self._radius_and_slope(phi)
        cos, sin = np.cos(phi), np.sin(phi)
        c = np.column_stack([r * cos, r * sin])
        dc = np.column_stack([dr * cos - r * sin, dr * sin + r * cos])
        return c, dc

    def _resample(self, n: int) -> np.ndarray:
        return self._point_and_tangent(self._phi_by_arclength(n))[0]

    def _phi_by_arclength(self, n: int) -> np.ndarray:
        fine = np.linspace(0.0, 2 * math.pi, 16 * max(n, 256) + 1)
        c, _ = self._point_and_tangent(fine)
        seg = np.hypot(*np.diff(c, axis=0).T)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        return np.interp(np.linspace(0.0, s[-1], n, endpoint=False), s, fine)

    @cached_property
    def _coarse_phi(self) -> np.ndarray:
        return self._phi_by_arclength(_N_COARSE)

    @cached_property
    def _tree(self) -> cKDTree:
        return cKDTree(self._point_and_tangent(self._coarse_phi)[0])


def _as_points(points: np.ndarray, allowed: tuple[int, ...]) -> np.ndarray:
    p = np.asarray(points, dtype=float)
    if p.ndim == 1 and p.shape[0] in allowed:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] not in allowed:
        raise ValueError(f"points of shape {p.shape}: expected (n, {' or '.join(map(str, allowed))})")
    if not np.all(np.isfinite(p)):
        raise ValueError("points contain NaN or infinite values: all coordinates must be finite")
    return p

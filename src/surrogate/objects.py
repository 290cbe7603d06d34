"""Superquadric objects (paper Eq. 1): validation, grasp-plane contour and exact signed distance.

An object lives in its own frame, centred at the origin, with a1 along the gripper's closing
direction x and a2 along the finger y. The grasp plane is z = 0, where the cross-section is the
superellipse |x/a1|^(2/e2) + |y/a2|^(2/e2) = 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from ._checks import finite_number
from ._superellipse import closest_points, contour_points, nearest_vertices, polar_points

__all__ = ["Superquadric", "ContourDistance", "load_library", "load_aliases", "find_object"]

_N_GRID = 1024  # polyline vertices that bracket the exact closest-point search


def _check_positive(name: str, value: float) -> float:
    if not finite_number(value) or value <= 0:
        raise ValueError(f"{name} = {value!r} mm: must be a finite number > 0")
    return float(value)


# Below this the contour's corners are sharper than the closest-point search resolves (at e2 =
# 0.01 its powers overflow); 0.02 is a box to within 0.1% of its size.
MIN_EXPONENT = 0.02


def _check_exponent(name: str, value: float) -> float:
    if not finite_number(value) or not MIN_EXPONENT <= value <= 2:
        raise ValueError(
            f"{name} = {value!r}: superquadric exponent must be in [{MIN_EXPONENT}, 2] (towards {MIN_EXPONENT} a box)"
        )
    return float(value)


@dataclass(frozen=True)
class ContourDistance:
    """Closest points on the grasp-plane contour for a batch of query points.

    Attributes:
        distance: (n,) signed distance, mm; positive outside the object.
        closest: (n, 2) closest contour points in the object frame, mm.
        normal: (n, 2) unit outward contour normals at the closest points.
        curvature: (n,) contour curvature at the closest points, 1/mm (positive: convex).
        phi: (n,) polar angles of the closest points, rad (to warm-start a later call).
        jet: (n, 6) c, dc/dphi, d2c/dphi2 at those angles (a later call's first Newton evaluation).
    """

    distance: np.ndarray
    closest: np.ndarray
    normal: np.ndarray
    curvature: np.ndarray
    phi: np.ndarray
    jet: np.ndarray


@dataclass(frozen=True)
class Superquadric:
    """A superquadric (paper Eq. 1); only a1, a2 and e2 shape the grasp plane z = 0.

    Args:
        a1: half-size along the closing direction x, mm.
        a2: half-size along the finger y, mm.
        e2: grasp-plane exponent in [MIN_EXPONENT, 2] = [0.02, 2]: 1 ellipse, -> 0.02 box, 2 diamond.
        e1: out-of-plane exponent in [0.02, 2] (kept for the 3D inside-outside function).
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

    @cached_property
    def min_curvature_radius(self) -> float:
        """Smallest radius of curvature of the contour, mm: 0 where e2 > 1 (pointed axis points)."""
        if self.e2 > 1.0:
            return 0.0
        _, curvature = self.curvature(self.vertex_angles)
        return float(1.0 / np.max(curvature))

    def curvature(self, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Contour points (n, 2) mm at the polar angles phi (n,) rad, and the contour's curvature
        there (n,) 1/mm (positive: the contour is convex; not finite at the axis points when e2 > 1)."""
        c, dc, ddc = polar_points(np.ascontiguousarray(phi, dtype=float).reshape(-1), self.a1, self.a2, 2.0 / self.e2)
        speed = np.hypot(dc[:, 0], dc[:, 1])
        return c, (dc[:, 0] * ddc[:, 1] - dc[:, 1] * ddc[:, 0]) / speed**3

    # ---- exact signed distance ---------------------------------------------------------------
    def signed_distance(
        self, points: np.ndarray, start: ContourDistance | None = None, exact: np.ndarray | None = None
    ) -> ContourDistance:
        """Exact signed distance from grasp-plane points to the contour.

        The nearest vertex of a polyline of the contour (or an earlier answer) seeds a short
        downhill walk to the bracket of each point's closest polar angle; a safeguarded Newton
        iteration on the smooth polar form then makes it exact to round-off.

        Args:
            points: (n, 2) points in the object frame, mm.
            start: the answer of an earlier call on this object for nearby points (same n): its
                closest angles replace the search where they still bracket the answer.
            exact: (n,) bool, default all; where False the earlier closest point is kept (the
                nearest polyline vertex's without a start), so the distance is an upper bound.
        Returns:
            ContourDistance with (n,) distances (positive outside), closest points, normals,
            curvatures and polar angles.
        """
        p = _as_points(points, allowed=(2,))
        n = len(p)
        if start is None:
            warm, vertex = np.full(n, np.nan), self.nearest_vertex(p)
            prev = (np.zeros((n, 2)), np.zeros((n, 2)), np.zeros(n), np.zeros(n, dtype=bool), np.full((n, 6), np.nan))
        else:
            if len(start.phi) != n:
                raise ValueError(f"start holds {len(start.phi)} points: expected {n}, one per point")
            warm, vertex = start.phi, np.full(n, -1, dtype=np.int64)
            prev = (start.closest, start.normal, start.curvature, start.distance < 0, start.jet)
        keep = np.ones(n, dtype=bool) if exact is None else np.asarray(exact, dtype=bool)
        dist, closest, normal, curvature, phi, inside, jet = closest_points(
            p, vertex, self.vertex_angles, warm, keep, *prev, self.a1, self.a2, 2.0 / self.e2
        )
        sign = np.where(inside, -1.0, 1.0)
        return ContourDistance(sign * dist, closest, normal, curvature, phi, jet)

    def nearest_vertex(self, points: np.ndarray) -> np.ndarray:
        """(n,) index into `vertex_angles` of the polyline vertex nearest each of (n, 2) points, mm."""
        return nearest_vertices(np.ascontiguousarray(points, dtype=float), self._vertices)

    # ---- internals ---------------------------------------------------------------------------
    def _radius_and_slope(self, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c, dc = self._point_and_tangent(phi)
        r = np.hypot(c[:, 0], c[:, 1])
        return r, np.einsum("ij,ij->i", c, dc) / r

    def _point_and_tangent(self, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return polar_points(np.ascontiguousarray(phi, dtype=float).reshape(-1), self.a1, self.a2, 2.0 / self.e2)[:2]

    def _points(self, phi: np.ndarray) -> np.ndarray:
        return contour_points(np.ascontiguousarray(phi, dtype=float).reshape(-1), self.a1, self.a2, 2.0 / self.e2)

    def _resample(self, n: int) -> np.ndarray:
        return self._points(self._phi_by_arclength(n))

    def _phi_by_arclength(self, n: int) -> np.ndarray:
        fine, s = self._arclength
        return np.interp(np.linspace(0.0, s[-1], n, endpoint=False), s, fine)

    @cached_property
    def _arclength(self) -> tuple[np.ndarray, np.ndarray]:
        """Polar angles of a fine polyline and the arc length at each, mm."""
        fine = np.linspace(0.0, 2 * math.pi, 4 * _N_GRID + 1)  # chords a quarter of the vertex spacing
        seg = np.hypot(*np.diff(self._points(fine), axis=0).T)
        return fine, np.concatenate([[0.0], np.cumsum(seg)])

    @cached_property
    def vertex_angles(self) -> np.ndarray:
        """(m,) increasing polar angles in [0, 2 pi) of the polyline that seeds closest-point searches."""
        return self._phi_by_arclength(_N_GRID)

    @cached_property
    def _vertices(self) -> np.ndarray:
        return self._points(self.vertex_angles)


def _as_points(points: np.ndarray, allowed: tuple[int, ...]) -> np.ndarray:
    p = np.asarray(points, dtype=float)
    if p.ndim == 1 and p.shape[0] in allowed:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] not in allowed:
        raise ValueError(f"points of shape {p.shape}: expected (n, {' or '.join(map(str, allowed))})")
    if not np.all(np.isfinite(p)):
        raise ValueError("points contain NaN or infinite values: all coordinates must be finite")
    return p


def library_path() -> Path:
    """The object library shipped with the package (package data): surrogate/library/ycb.csv."""
    return Path(__file__).resolve().parent / "library" / "ycb.csv"


def load_library(path: str | None = None) -> dict[str, Superquadric]:
    """Named objects as grasp-plane superquadrics, from a CSV with columns name, a1, a2, e2[, e1, a3]."""
    return _objects(_library_rows(path), path)


def load_aliases(path: str | None = None) -> dict[str, str]:
    """Other names of the library's objects (the CSV's optional `aliases` column, ';'-separated):
    alias -> name, e.g. pringles -> chips_can."""
    return _aliases(_library_rows(path))


def find_object(name: str, path: str | None = None) -> tuple[str, Superquadric]:
    """A library object by its name or an alias, ignoring case, spaces and hyphens:
    "Pringles" -> ("chips_can", Superquadric(...)). An unknown name raises ValueError with the
    known names and the closest matches."""
    import difflib

    rows = _library_rows(path)
    library, aliases = _objects(rows, path), _aliases(rows)
    key = _name_key(name)
    by_key = {_name_key(n): n for n in library} | {_name_key(a): n for a, n in aliases.items()}
    if key in by_key:
        return by_key[key], library[by_key[key]]
    close = difflib.get_close_matches(key, list(by_key), n=3, cutoff=0.6)
    hint = f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""
    also = f" (also: {', '.join(f'{a} = {n}' for a, n in sorted(aliases.items()))})" if aliases else ""
    raise ValueError(f"object {name!r} is not in the library{hint}; known: {', '.join(sorted(library))}{also}")


def _objects(rows: list[dict[str, str]], path: str | None) -> dict[str, Superquadric]:
    objects: dict[str, Superquadric] = {}
    for row in rows:
        try:
            objects[row["name"]] = Superquadric(
                float(row["a1"]),
                float(row["a2"]),
                float(row["e2"]),
                e1=float(row.get("e1") or 1.0),
                a3=float(row["a3"]) if row.get("a3") else None,
            )
        except (KeyError, ValueError) as err:
            raise ValueError(f"{_library_file(path)}: row {row.get('name', '?')!r}: {err}") from None
    return objects


def _aliases(rows: list[dict[str, str]]) -> dict[str, str]:
    return {
        alias.strip(): row["name"] for row in rows for alias in (row.get("aliases") or "").split(";") if alias.strip()
    }


def _name_key(name: str) -> str:
    return "_".join(str(name).lower().replace("-", " ").split())


def _library_file(path: str | None) -> Path:
    file = Path(path) if path is not None else library_path()
    if not file.exists():
        raise ValueError(f"{file}: no such object library")
    return file


def _library_rows(path: str | None) -> list[dict[str, str]]:
    import csv

    with open(_library_file(path), newline="") as f:
        return list(csv.DictReader(f))

"""The fin-ray finger as a plane region, and its graded triangle mesh for scikit-fem.

Every member of the beam frame becomes a rectangle of its thickness around its centre line; the
union, clipped to y >= 0, is meshed by `triangle` with element sizes set by the local member
thickness and graded finer towards re-entrant corners (where ribs meet flanks).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import shapely
import triangle
from shapely.geometry import LineString, Polygon, box
from shapely.geometry.polygon import orient
from skfem import MeshTri

from ..geometry import FingerGeometry, FinRayDesign, build_frame, rib_heights

__all__ = ["Member", "members", "finger_polygon", "load_height", "size_field", "mesh_polygon", "finger_mesh"]

Member = tuple[tuple[float, float], tuple[float, float], float]  # centre line start, end (mm), thickness (mm)


def members(design: FinRayDesign, geometry: FingerGeometry) -> list[Member]:
    """The frame's members as centre lines with thickness, placed exactly as build_frame does.

    The flanks are extended 1 mm below y = 0 along their axes so that clipping leaves a straight
    base on y = 0.

    Returns:
        [front flank, back flank, rib 1, ..., rib n]: ((x0, y0), (x1, y1), thickness), mm.
    """
    g = geometry
    ext = 1.0
    front_y = rib_heights(design, g)
    slope = g.W / g.L  # back flank: x = -W (1 - y / L), the same intersection as build_frame
    denom = math.cos(design.rib_angle) - slope * math.sin(design.rib_angle)
    run = g.W * (1 - front_y / g.L) / denom
    back_y = front_y - run * math.sin(design.rib_angle)
    back_x = -g.W * (1 - back_y / g.L)
    out: list[Member] = [
        ((0.0, -ext), (0.0, g.L), g.t),
        ((-g.W * (1 + ext / g.L), -ext), (0.0, g.L), g.t),
    ]
    out += [((float(xb), float(yb)), (0.0, float(yf)), design.a) for xb, yb, yf in zip(back_x, back_y, front_y)]
    return out


def finger_polygon(design: FinRayDesign, geometry: FingerGeometry) -> Polygon:
    """The finger region: union of the member rectangles clipped to y >= 0, mm.

    Returns:
        a shapely Polygon whose holes are the cells between ribs.
    """
    rects = [LineString([p0, p1]).buffer(t / 2, cap_style="flat") for p0, p1, t in members(design, geometry)]
    g = geometry
    region = shapely.union_all(rects).intersection(box(-2 * g.W, 0.0, g.W, 2 * g.L))
    if not isinstance(region, Polygon):
        raise ValueError(f"the finger region is a {region.geom_type}, expected one Polygon: check the geometry")
    return orient(region.simplify(1e-9), 1.0)  # exterior counter-clockwise: the region lies on the left


def load_height(design: FinRayDesign, geometry: FingerGeometry, y_load: float | None = None) -> float:
    """The front-flank node of the beam frame nearest y_load (default 0.55 L), mm.

    Both models are loaded at this height so that they compare like with like.
    """
    frame = build_frame(design, geometry)
    target = 0.55 * geometry.L if y_load is None else float(y_load)
    if not 0 < target <= geometry.L:
        raise ValueError(f"y_load = {target} mm: must be in (0, L] = (0, {geometry.L}]")
    y = frame.nodes[frame.front, 1]
    return float(y[np.argmin(np.abs(y - target))])


def _reflex_corners(poly: Polygon) -> np.ndarray:
    """(c, 2) vertices where the region's interior angle exceeds 180 degrees, mm."""
    corners = []
    for ring in [poly.exterior, *poly.interiors]:
        p = np.asarray(ring.coords)[:-1]
        d_in, d_out = p - np.roll(p, 1, axis=0), np.roll(p, -1, axis=0) - p
        cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
        # Interior on the left of every ring (orient(..., 1.0)): a right turn is a reflex corner.
        corners.append(p[cross < -1e-12 * np.linalg.norm(d_in, axis=1) * np.linalg.norm(d_out, axis=1)])
    return np.vstack(corners) if corners else np.zeros((0, 2))


def _segment_distance(x: np.ndarray, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """(n,) distance of points x (n, 2) from the segment p0-p1, mm."""
    d = p1 - p0
    s = np.clip((x - p0) @ d / (d @ d), 0.0, 1.0)
    return np.linalg.norm(x - (p0 + s[:, None] * d), axis=1)


def size_field(
    member_list: Sequence[Member], corners: np.ndarray, across: float, corner_ratio: float, grading: float
) -> Callable[[np.ndarray], np.ndarray]:
    """Target element size h(x), mm, for points x (n, 2).

    Inside a member h = thickness / across; it grows by `grading` per mm of distance away from the
    member, and is corner_ratio times the local size at a re-entrant corner, growing from there.
    The minimum over these is Lipschitz, so the mesh grades smoothly.
    """
    segs = [(np.asarray(p0, float), np.asarray(p1, float), t) for p0, p1, t in member_list]

    def inside(x: np.ndarray) -> np.ndarray:
        """(n,) size of the thinnest member holding each point, inf outside every member."""
        out = np.full(len(x), np.inf)
        for p0, p1, t in segs:
            out = np.where(_segment_distance(x, p0, p1) <= t / 2 + 1e-9, np.minimum(out, t / across), out)
        return out

    at_corners = corner_ratio * inside(corners) if len(corners) else np.zeros(0)

    def h(x: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(x)
        out = np.full(len(x), np.inf)
        for p0, p1, t in segs:
            out = np.minimum(out, t / across + grading * np.maximum(_segment_distance(x, p0, p1) - t / 2, 0.0))
        if len(corners):
            dist = np.linalg.norm(x[:, None, :] - corners[None, :, :], axis=2)
            out = np.minimum(out, np.min(at_corners[None, :] + grading * dist, axis=1))
        return out

    return h


def _subdivide(p0: np.ndarray, p1: np.ndarray, h: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """Points on p0 -> p1 (p0 included, p1 not), spaced by the size field: (k, 2) mm."""
    length = float(np.linalg.norm(p1 - p0))
    s = np.linspace(0.0, 1.0, max(16, math.ceil(8 * length / float(np.min(h(np.vstack([p0, p1]))))) + 1))
    x = p0 + s[:, None] * (p1 - p0)
    density = length / h(x)  # elements per unit of s
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(s))])
    n = max(1, round(cum[-1]))
    s_new = np.interp(np.arange(n) * cum[-1] / n, cum, s)
    return p0 + s_new[:, None] * (p1 - p0)


def mesh_polygon(
    poly: Polygon,
    h: Callable[[np.ndarray], np.ndarray],
    *,
    extra: np.ndarray | None = None,
    min_angle: float = 30.0,
) -> MeshTri:
    """Triangulate a polygon (holes allowed) with element sizes following h.

    The boundary is split by h, triangle fills the inside (quality min_angle degrees), and one
    refinement pass caps every triangle's area at that of an equilateral triangle of side h at its
    centroid, so the inside follows h too.

    Args:
        poly: the region, mm.
        h: target element size for points (n, 2), returns (n,), mm.
        extra: (k, 2) points on the boundary that must be mesh vertices (e.g. ends of a load patch).
        min_angle: smallest triangle angle, degrees (triangle's q switch; at most about 34).
    Returns:
        a linear MeshTri; use ElementTriP2 on it for quadratic triangles (edges are straight).
    """
    rings = [np.asarray(r.coords)[:-1] for r in [poly.exterior, *poly.interiors]]
    if extra is not None:
        rings = [_insert_points(r, np.atleast_2d(extra)) for r in rings]
    vertices, segments = [], []
    for ring in rings:
        pts = np.vstack([_subdivide(ring[i], ring[(i + 1) % len(ring)], h) for i in range(len(ring))])
        start = sum(len(v) for v in vertices)
        idx = start + np.arange(len(pts))
        vertices.append(pts)
        segments.append(np.column_stack([idx, np.roll(idx, -1)]))
    holes = [np.asarray(Polygon(r).representative_point().coords[0]) for r in poly.interiors]
    pslg = {"vertices": np.vstack(vertices), "segments": np.vstack(segments)}
    if holes:
        pslg["holes"] = np.vstack(holes)
    tri = triangle.triangulate(pslg, f"pq{min_angle:g}")
    centroids = tri["vertices"][tri["triangles"]].mean(axis=1)
    tri["triangle_max_area"] = (math.sqrt(3) / 4 * h(centroids) ** 2)[:, None]
    tri = triangle.triangulate(tri, f"rpq{min_angle:g}a")
    return MeshTri(np.ascontiguousarray(tri["vertices"].T), np.ascontiguousarray(tri["triangles"].T))


def _insert_points(ring: np.ndarray, points: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """The ring (k, 2) with each point that lies on one of its edges inserted as a vertex."""
    out = [ring[0]]
    for i in range(len(ring)):
        p0, p1 = ring[i], ring[(i + 1) % len(ring)]
        d = p1 - p0
        s = (points - p0) @ d / (d @ d)
        off = np.abs((points[:, 0] - p0[0]) * d[1] - (points[:, 1] - p0[1]) * d[0]) / np.linalg.norm(d)
        on = (s > tol) & (s < 1 - tol) & (off < tol)
        for si in np.sort(s[on]):
            out.append(p0 + si * d)
        if i < len(ring) - 1:
            out.append(p1)
    return np.vstack(out)


def finger_mesh(
    design: FinRayDesign,
    geometry: FingerGeometry | None = None,
    *,
    across: float = 3.0,
    y_load: float | None = None,
    patch: float = 2.0,
    corner_ratio: float = 0.3,
    grading: float = 0.3,
) -> MeshTri:
    """The finger as a graded triangle mesh with boundaries "base" (y = 0) and "load".

    Args:
        design: rib thickness, spacing and angle.
        geometry: finger dimensions; DESIGN.md's defaults when None.
        across: elements across the thickness of every member (>= 1); the refinement parameter.
        y_load: centre of the load patch on the outer front surface x = t/2, mm; the nearest
            front-flank frame node to it (load_height), 0.55 L when None.
        patch: length of the load patch along the flank, mm, in (0, L/4].
        corner_ratio: element size at a re-entrant corner relative to the members' there, in (0, 1].
        grading: growth of the element size per mm of distance, in (0, 1].
    Returns:
        MeshTri, mm, with mesh.boundaries["base"] and mesh.boundaries["load"] (facet ids).
    """
    g = geometry or FingerGeometry()
    if not (math.isfinite(across) and across >= 1):
        raise ValueError(f"across = {across!r}: elements across a member must be >= 1")
    if not 0 < patch <= g.L / 4:
        raise ValueError(f"patch = {patch!r} mm: must be in (0, L/4] = (0, {g.L / 4}]")
    if not 0 < corner_ratio <= 1:
        raise ValueError(f"corner_ratio = {corner_ratio!r}: must be in (0, 1]")
    if not 0 < grading <= 1:
        raise ValueError(f"grading = {grading!r}: must be in (0, 1]")
    yc = load_height(design, g, y_load)
    lo, hi = max(yc - patch / 2, 0.0), min(yc + patch / 2, g.L)
    poly = finger_polygon(design, g)
    h = size_field(members(design, g), _reflex_corners(poly), across, corner_ratio, grading)
    mesh = mesh_polygon(poly, h, extra=np.array([[g.t / 2, lo], [g.t / 2, hi]]))
    tol = 1e-6 * g.t
    return mesh.with_boundaries(
        {
            "base": lambda x: np.abs(x[1]) < tol,
            "load": lambda x: (np.abs(x[0] - g.t / 2) < tol) & (x[1] > lo) & (x[1] < hi),
        }
    )

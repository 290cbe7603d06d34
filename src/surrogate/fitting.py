"""Superquadrics from the real world: fitting to contour points and point clouds, and meshes.

The method of Jaklic, Leonardis & Solina (2000): bounded least squares, from several starts
(principal axes, a few exponents), with a robust loss (soft L1) so that outliers pull little. A
contour's residual is the inside-outside function weighted by sqrt(a1 a2), which behaves like a
distance and does not favour small shapes; a cloud's is the radial distance to the surface (along
the ray from the centre), on which the weighted function let a wrong, far larger shape win.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from .objects import Superquadric

__all__ = ["SuperquadricFit", "fit_superquadric", "load_points", "from_mesh", "from_points", "fit_file", "MESH_FILES"]

MESH_FILES = (".stl", ".obj")  # fitted as meshes by default (a .ply may hold either)

E_BOUNDS = (0.1, 1.9)


@dataclass(frozen=True)
class SuperquadricFit:
    """A fitted superquadric and its pose.

    Attributes:
        shape: the superquadric in its own frame (a1 along its x, a2 along its y).
        centre: (2,) or (3,) position of its centre, mm.
        rotation: (2, 2) or (3, 3) matrix whose columns are its axes in the data frame.
        residual: RMS over the inliers of the residual, mm: the weighted inside-outside function
            of a contour (about a distance to it), the radial distance to the surface of a cloud.
        inliers: (n,) bool, points the robust fit did not treat as outliers.
    """

    shape: Superquadric
    centre: np.ndarray
    rotation: np.ndarray
    residual: float
    inliers: np.ndarray


def _rot2(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s], [s, c]])


def _rot3(v: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(v).as_matrix()


def _residual_2d(params: np.ndarray, p: np.ndarray) -> np.ndarray:
    a1, a2, e2, cx, cy, t = params
    local = (p - [cx, cy]) @ _rot2(t)
    F = np.abs(local[:, 0] / a1) ** (2 / e2) + np.abs(local[:, 1] / a2) ** (2 / e2)
    # F^(e2/2) is the radial "norm" of the point relative to the surface: (F^(e2/2) - 1) * size ~ distance.
    return math.sqrt(a1 * a2) * (np.power(F, e2 / 2) - 1.0)


def _residual_3d(params: np.ndarray, p: np.ndarray) -> np.ndarray:
    a1, a2, a3, e1, e2 = params[:5]
    local = (p - params[5:8]) @ _rot3(params[8:11])
    xy = np.abs(local[:, 0] / a1) ** (2 / e2) + np.abs(local[:, 1] / a2) ** (2 / e2)
    F = xy ** (e2 / e1) + np.abs(local[:, 2] / a3) ** (2 / e1)
    # The radial distance: F is homogeneous of degree 2 / e1, so the ray from the centre through a
    # point meets the surface at F^(-e1/2) of the point's distance. The weighted inside-outside
    # function, as the 2D fit uses, scored a flat, pointed shape (a = (54, 23, 10) mm, e1 1.9,
    # e2 0.11, in a noisy cloud with outliers) worse than a slab 81 mm by 808 mm.
    return np.linalg.norm(local, axis=1) * (1.0 - np.power(np.maximum(F, 1e-300), -e1 / 2))


def _check_points(points: np.ndarray, source: str = "points") -> np.ndarray:
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] not in (2, 3):
        raise ValueError(f"{source}: points of shape {p.shape}; expected (n, 2) contour points or an (n, 3) cloud")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{source}: points contain NaN or infinite values")
    if len(p) < 10:
        raise ValueError(f"{source}: {len(p)} points; a superquadric fit needs at least 10")
    return p


MIN_SPREAD_RATIO = 0.02  # the narrower in-plane extent of a point set, over its longest, below which it is a line
SUBSAMPLE = 2000  # points the starts are fitted on (all of a smaller set): fewer let a wrong basin win
# The starts' half-sizes span this percentile to its complement along each axis, not the whole
# range, which spans the outliers too: from the whole range (1.5 times its height), a box-like cloud
# (a = (10, 13, 35) mm, e1 0.125, 5% outliers) slid into a fit twice its height that dropped one
# end's points as outliers.
START_PERCENTILE = 2.0


def fit_superquadric(
    points: np.ndarray, *, plane: str = "grasp", loss: str = "soft_l1", height: np.ndarray | None = None
) -> SuperquadricFit:
    """Fit a superellipse to (n, 2) contour points or a superquadric to an (n, 3) point cloud.

    Args:
        points: (n, 2) or (n, 3), mm, n >= 10.
        plane: "grasp": the fitted frame's z = 0 is the grasp plane, so `shape` can be passed to
            predict_design as it is (a1, a2, e2 in that plane).
        loss: scipy least_squares loss; "soft_l1" (robust, default) or "linear".
        height: (3,) direction of the object's height in the cloud's frame (normal to the grasp
            plane), where known: the fit's z starts along the principal axis nearest it. Without
            it every principal axis is tried as z, and the best fit's z need not be the height
            (a box fits as well on any of its axes).
    Returns:
        SuperquadricFit with the shape, its pose and the residual.
    """
    if plane != "grasp":
        raise ValueError(f"plane = {plane!r}: only 'grasp' (the fitted frame's z = 0) is supported")
    p = _check_points(points)
    d = p.shape[1]
    centre = np.median(p, axis=0)
    _, _, vt = np.linalg.svd(p - centre, full_matrices=False)
    axes = vt.T  # columns: principal directions, largest spread first
    spread = np.ptp((p - centre) @ axes, axis=0)
    scale = float(np.max(spread)) / 2
    if spread[:2].min() < MIN_SPREAD_RATIO * spread[0]:
        # A segment (or a sliver): any superellipse through it fits, its size along the thin
        # direction is a guess.
        raise ValueError(
            f"points: a degenerate set ({spread[0]:.3g} mm long but {spread[1]:.3g} mm across); a contour or "
            "a surface is needed to fit a shape"
        )
    f_scale = 0.01 * scale  # residuals beyond about 1% of the size weigh like outliers
    fun = _residual_2d if d == 2 else _residual_3d
    if d == 2:
        lo = [1e-3 * scale, 1e-3 * scale, E_BOUNDS[0], -np.inf, -np.inf, -np.inf]
        hi = [10 * scale, 10 * scale, E_BOUNDS[1], np.inf, np.inf, np.inf]
    else:
        lo = [1e-3 * scale] * 3 + [E_BOUNDS[0]] * 2 + [-np.inf] * 6
        hi = [10 * scale] * 3 + [E_BOUNDS[1]] * 2 + [np.inf] * 6
    # Several starts on a subsample, the best one refined on every point.
    rng = np.random.default_rng(0)
    sub = p[rng.choice(len(p), size=min(len(p), SUBSAMPLE), replace=False)]
    zs = list(range(d))
    if height is not None:
        h = np.asarray(height, dtype=float).reshape(-1)
        if d != 3 or h.shape != (3,) or not np.all(np.isfinite(h)) or not np.any(h):
            raise ValueError(f"height = {height!r}: expected a non-zero (3,) direction, for an (n, 3) cloud")
        zs = [int(np.argmax(np.abs(axes.T @ h)))]
    starts = list(_starts(p, centre, axes, zs))
    fits = []
    for x0 in starts:
        x0 = np.clip(x0, np.array(lo) + 1e-9, np.array(hi) - 1e-9)
        sol = least_squares(
            fun, x0, bounds=(lo, hi), args=(sub,), loss=loss, f_scale=f_scale, x_scale="jac", max_nfev=150
        )
        fits.append((float(np.sum(_robust(sol.fun, f_scale))), sol.x))
    x0 = min(fits, key=lambda t: t[0])[1]
    sol = least_squares(fun, x0, bounds=(lo, hi), args=(p,), loss=loss, f_scale=f_scale, x_scale="jac", max_nfev=500)
    x, r = sol.x, sol.fun
    inliers = np.abs(r) <= 3 * f_scale if loss != "linear" else np.ones(len(r), dtype=bool)
    if loss != "linear" and inliers.sum() >= 10 and not inliers.all():
        # Plain least squares on the inliers: the robust loss found them; it no longer biases the fit.
        inliers = np.abs(r) <= 3.0 * max(float(np.sqrt(np.median(r**2))) * 1.4826, 1e-12)
        sol = least_squares(fun, x, bounds=(lo, hi), args=(p[inliers],), x_scale="jac", max_nfev=300)
        x = sol.x
        r = fun(x, p)
    rms = float(np.sqrt(np.mean(r[inliers] ** 2))) if inliers.any() else float("nan")
    if d == 2:
        shape = Superquadric(float(x[0]), float(x[1]), float(x[2]))
        return SuperquadricFit(shape, x[3:5].copy(), _rot2(float(x[5])), rms, inliers)
    shape = Superquadric(float(x[0]), float(x[1]), float(x[4]), e1=float(x[3]), a3=float(x[2]))
    return SuperquadricFit(shape, x[5:8].copy(), _rot3(x[8:11]), rms, inliers)


def _starts(p: np.ndarray, centre: np.ndarray, axes: np.ndarray, zs: list[int]):  # a generator of start vectors
    """Start vectors: principal axes in every order that matters (in 3D, each of `zs` as the z), a few exponents."""
    from scipy.spatial.transform import Rotation

    if p.shape[1] == 2:
        # The principal axes, swapped, and turned by 45 degrees: a square's axes are not its
        # principal directions (its covariance is isotropic).
        t_axes = math.atan2(axes[1, 0], axes[0, 0])
        for turn in (0.0, math.pi / 2, math.pi / 4):
            t0 = t_axes + turn
            R = np.array([[math.cos(t0), -math.sin(t0)], [math.sin(t0), math.cos(t0)]])
            half = _half_extents((p - centre) @ R)
            for e in (0.3, 1.0, 1.6):
                yield np.array([half[0], half[1], e, centre[0], centre[1], t0])
        return
    for z in zs:  # each principal axis as the superquadric's z ...
        order = [i for i in range(3) if i != z] + [z]
        R0 = axes[:, order]
        if np.linalg.det(R0) < 0:
            R0 = R0 * [1, 1, -1]
        for turn in (0.0, math.pi / 4):  # ... and turned 45 degrees about it (isotropic cross-sections)
            R = R0 @ Rotation.from_rotvec([0.0, 0.0, turn]).as_matrix()
            half = _half_extents((p - centre) @ R)
            rv = Rotation.from_matrix(R).as_rotvec()
            for e1, e2 in ((0.5, 0.5), (1.0, 1.0), (1.5, 1.5), (0.5, 1.5), (1.5, 0.5)):
                yield np.concatenate([half, [e1, e2], centre, rv])


def _half_extents(local: np.ndarray) -> np.ndarray:
    """(d,) half-sizes, mm, of (n, d) points along their frame's axes, from START_PERCENTILE in."""
    lo, hi = np.percentile(local, [START_PERCENTILE, 100.0 - START_PERCENTILE], axis=0)
    return np.maximum(0.5 * (hi - lo), 1e-3)


def _robust(r: np.ndarray, f_scale: float) -> np.ndarray:
    z = (r / f_scale) ** 2
    return 2 * f_scale**2 * (np.sqrt(1 + z) - 1)


def load_points(path: str | Path) -> np.ndarray:
    """Points from a .npy, .xyz (whitespace columns) or .ply file, or sampled from a mesh file."""
    file = Path(path)
    if not file.exists():
        raise ValueError(f"{file}: no such file")
    if file.stat().st_size == 0:
        raise ValueError(f"{file}: the file is empty")
    suffix = file.suffix.lower()
    try:
        if suffix == ".npy":
            pts = np.load(file, allow_pickle=False)
        elif suffix in (".xyz", ".txt", ".csv"):
            pts = np.loadtxt(file, delimiter="," if suffix == ".csv" else None)
        elif suffix in (".ply", ".stl", ".obj", ".off"):
            import trimesh

            loaded = trimesh.load(file, force=None)
            if isinstance(loaded, trimesh.Trimesh) and len(loaded.faces):
                pts = loaded.sample(5000, seed=0)
            elif hasattr(loaded, "vertices"):
                pts = np.asarray(loaded.vertices)
            else:
                raise ValueError("no vertices")
        else:
            raise ValueError(f"unknown suffix {suffix!r}; use .npy, .xyz, .ply, .stl or .obj")
    except ValueError as err:
        raise ValueError(f"{file}: cannot read points ({err})") from None
    except Exception as err:  # noqa: BLE001 - any parser failure means "not a point file"
        raise ValueError(f"{file}: not a point cloud or mesh ({type(err).__name__}: {err})") from None
    return _check_points(np.atleast_2d(pts), str(file))


def from_mesh(path: str | Path, *, grasp_axis: int = 2) -> SuperquadricFit:
    """Fit a superquadric to an STL, OBJ or PLY mesh by sampling its surface.

    Args:
        path: the mesh file.
        grasp_axis: the mesh axis (0, 1, 2 = x, y, z) normal to the grasp plane: the object's
            height, along which the fingers do not close.
    """
    _check_axis(grasp_axis)
    pts = load_points(path)
    if pts.shape[1] != 3:
        raise ValueError(f"{path}: a mesh gives 3D points, got shape {pts.shape}")
    order = [i for i in range(3) if i != grasp_axis] + [grasp_axis]
    fit = fit_superquadric(pts[:, order], height=np.array([0.0, 0.0, 1.0]))
    return fit


def from_points(path: str | Path, *, grasp_axis: int | None = None) -> SuperquadricFit:
    """Fit a point file: (n, 2) contour points in the grasp plane, or an (n, 3) cloud whose height
    (normal to the grasp plane) is `grasp_axis` (0, 1, 2 = x, y, z; None: z, as a mesh's). A box
    fits as well on any of its axes, so the height is given, not found."""
    points = load_points(path)
    if points.shape[1] == 2:
        if grasp_axis is not None:
            raise ValueError(
                f"grasp_axis = {grasp_axis}: {path} holds (n, 2) contour points, already in the grasp plane"
            )
        return fit_superquadric(points)
    axis = 2 if grasp_axis is None else _check_axis(grasp_axis)
    return fit_superquadric(points, height=np.eye(3)[axis])


def fit_file(path: str | Path, *, grasp_axis: int | None = None, mesh: bool | None = None) -> SuperquadricFit:
    """Fit a point or mesh file: as a mesh (`from_mesh`) when `mesh`, or by default where its suffix
    is a mesh's (MESH_FILES), else as points (`from_points`); grasp_axis as theirs (None: z)."""
    if mesh is None:
        mesh = Path(path).suffix.lower() in MESH_FILES
    if mesh:
        return from_mesh(path, grasp_axis=2 if grasp_axis is None else grasp_axis)
    return from_points(path, grasp_axis=grasp_axis)


def _check_axis(grasp_axis: int) -> int:
    if grasp_axis not in (0, 1, 2):
        raise ValueError(f"grasp_axis = {grasp_axis!r}: must be 0, 1 or 2 (x, y, z)")
    return grasp_axis

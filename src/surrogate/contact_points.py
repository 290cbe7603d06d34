"""Where the contact points sit along the front flank: their spacing, from the curvature of the object they can meet."""

from __future__ import annotations

import math

import numpy as np

from .frame import Frame
from .objects import Superquadric

__all__ = ["contact_spacing", "contact_spacings"]


def contact_spacing(obj: Superquadric, t: float, sag: float = 1e-3) -> float:
    """Contact-point spacing (mm) that resolves the object's sharpest point for flank thickness t.

    The flank surface touches the object where its axis touches the object grown by t/2, whose
    sharpest radius is rho_min + t/2; a chord of length s on it sags by s^2 / (8 radius).
    """
    return float(_sag_spacing(obj.min_curvature_radius, t, sag))


def _sag_spacing(radius: float | np.ndarray, t: float, sag: float) -> np.ndarray:
    """Chord length (mm) on a surface of radius `radius` + t/2 that sags by sag * t, in [0.05 t, 0.5 t]
    (one per radius, mm)."""
    return np.clip(np.sqrt(8.0 * (np.asarray(radius, dtype=float) + t / 2) * sag * t), 0.05 * t, 0.5 * t)


def contact_spacings(
    obj: Superquadric, frame: Frame, height: float, t: float, reach: float, sag: float = 1e-3
) -> np.ndarray:
    """Contact-point spacing (mm) of each front-flank element, (k,) in frame.front_elements order.

    Each element gets the spacing `contact_spacing` asks for the sharpest point of the object's
    side facing the finger (x <= 0 about its centre) whose height, with the object centred at
    `height` mm above the base, lies within `reach` mm of the element's own heights; an element
    that no part of the object comes that near gets the coarsest, 0.5 t. A pointed object's tip
    then asks for fine points only where the flank can meet it.
    """
    phi = np.linspace(0.5 * math.pi, 1.5 * math.pi, 2001)  # the facing half, its axis point included
    with np.errstate(over="ignore", invalid="ignore"):  # e2 > 1: the axis points, set to 0 below
        c, curvature = obj.curvature(phi)
    rho = np.where(curvature > 0, 1.0 / np.maximum(curvature, 1e-300), np.inf)
    if obj.e2 > 1.0:
        rho[[0, len(phi) // 2, -1]] = 0.0  # pointed axis points: infinite curvature
    y = height + c[:, 1]
    ends = frame.nodes[frame.elements[frame.front_elements]][:, :, 1]  # (k, 2) heights, mm
    lo, hi = ends.min(axis=1) - reach, ends.max(axis=1) + reach
    order = np.argsort(y)
    ys, rs = y[order], rho[order]
    first, end = np.searchsorted(ys, lo), np.searchsorted(ys, hi, side="right")
    reached = end > first
    spacings = np.full(len(lo), 0.5 * t)
    if reached.any():
        # Each reached element's sharpest radius, the minimum over its run of samples, in one
        # pass: reduceat over the (first, end) pairs, an infinite sample closing the last run.
        bounds = np.column_stack([first[reached], end[reached]]).reshape(-1)
        spacings[reached] = _sag_spacing(np.minimum.reduceat(np.append(rs, np.inf), bounds)[::2], t, sag)
    return spacings

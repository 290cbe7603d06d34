"""The design variables of a fin-ray finger (a, h, rib angle) and the dimensions every design shares."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ._checks import finite_number

__all__ = ["FinRayDesign", "FingerGeometry", "MIN_ELEMENT_SIZE"]

MIN_ELEMENT_SIZE = 0.25  # mm: a tenth of the default, about 2000 elements over the finger


def _finite(name: str, value: float, unit: str) -> float:
    if not finite_number(value):
        raise ValueError(f"{name} = {value!r} {unit}: must be a finite number")
    return float(value)


@dataclass(frozen=True)
class FinRayDesign:
    """The design variables of one finger.

    Args:
        a: rib thickness, mm, in (0, h).
        h: rib spacing, mm; ribs sit at heights k*h, k = 1..n, up to L - tip_margin.
        rib_angle: rib inclination from the horizontal, rad, in (-pi/4, pi/4); positive tilts the
            rib's back end down towards the base.
    """

    a: float
    h: float
    rib_angle: float = 0.0

    def __post_init__(self) -> None:
        a = _finite("a", self.a, "mm")
        h = _finite("h", self.h, "mm")
        angle = _finite("rib_angle", self.rib_angle, "rad")
        if h <= 0:
            raise ValueError(f"h = {h} mm: rib spacing must be > 0")
        if not 0 < a < h:
            raise ValueError(f"a = {a} mm: rib thickness must be in (0, h) = (0, {h})")
        if not -math.pi / 4 < angle < math.pi / 4:
            raise ValueError(f"rib_angle = {angle} rad: must be in (-pi/4, pi/4)")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "h", h)
        object.__setattr__(self, "rib_angle", angle)


@dataclass(frozen=True)
class FingerGeometry:
    """Finger dimensions shared by every design, mm.

    Args:
        L: finger length (base to tip).
        W: base width (front flank to back flank at y = 0).
        t: flank thickness.
        b: out-of-plane depth of every member.
        tip_margin: no rib above L - tip_margin.
        element_size: target beam element length; the mesh-convergence test halves it.
        joints: rigid end zones where a rib meets a flank: the members overlap there and the
            material is nearly rigid, where a centre-line frame counts it as flexible.
        joint_zone: length of each zone as a fraction of the adjoining member's half-width,
            measured along the member's axis (0.5, checked against the plane continuum in
            benchmarks/continuum.py).
        shear: Timoshenko shear deformation (shear factor 5/6) in every member.
        strip: the wide-strip moment-curvature law (fe.strip) in members at least
            fe.strip.MIN_ASPECT thicknesses deep.
        The last four make the finger's frame model; `classic()` turns them all off, the
        centre-line Euler-Bernoulli frame.
    """

    L: float = 100.0
    W: float = 30.0
    t: float = 1.5
    b: float = 20.0
    tip_margin: float = 5.0
    element_size: float = 2.5
    joints: bool = True
    joint_zone: float = 0.5
    shear: bool = True
    strip: bool = True

    def __post_init__(self) -> None:
        for key in ("L", "W", "t", "b", "element_size"):
            value = _finite(key, getattr(self, key), "mm")
            if value <= 0:
                raise ValueError(f"{key} = {value} mm: must be > 0")
        if self.element_size < MIN_ELEMENT_SIZE:
            # Converged well above this (the mesh test halves 2.5 mm); below it a case takes minutes.
            raise ValueError(f"element_size = {self.element_size} mm: must be at least {MIN_ELEMENT_SIZE} mm")
        margin = _finite("tip_margin", self.tip_margin, "mm")
        if not 0 <= margin < self.L:
            raise ValueError(f"tip_margin = {margin} mm: must be in [0, L) = [0, {self.L})")
        if self.t >= self.W:
            raise ValueError(f"t = {self.t} mm: flank thickness must be below the base width W = {self.W}")
        for key in ("joints", "shear", "strip"):
            if not isinstance(getattr(self, key), (bool, np.bool_)):
                raise ValueError(f"{key} = {getattr(self, key)!r}: must be true or false")
        zone = _finite("joint_zone", self.joint_zone, "")
        if not 0 <= zone <= 1:
            raise ValueError(f"joint_zone = {zone}: must be in [0, 1] (a fraction of the adjoining half-width)")

    def classic(self) -> FingerGeometry:
        """The same finger as a classic centre-line Euler-Bernoulli frame (no joints, shear or strip law)."""
        return replace(self, joints=False, shear=False, strip=False)

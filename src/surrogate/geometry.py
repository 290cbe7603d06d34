"""Fin-ray finger geometry: a design (a, h) and finger dimensions -> a plane beam frame.

Finger frame: the base lies on y = 0, the front (contact) flank runs from (0, 0) to the tip (0, L),
the back flank from (-W, 0) to the tip, and ribs join the two flanks rigidly at heights k*h.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ._checks import finite_number

__all__ = ["FinRayDesign", "FingerGeometry", "Frame", "build_frame", "joint_offset", "MIN_ELEMENT_SIZE"]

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


@dataclass(frozen=True)
class Frame:
    """A plane frame of beams, buildable by hand.

    Args:
        nodes: (n, 2) node coordinates, mm.
        elements: (m, 2) int node ids of each beam.
        thickness: (m,) in-plane section thickness, mm.
        depth: out-of-plane depth b, mm (area b*t, I = b*t^3/12).
        front: node ids of the contact flank, base to tip (empty when there is none).
        base: node ids clamped to the rigid base.
        offsets: (m, 2) lengths of rigid end zones at each element's first and second node,
            along its axis, mm; zeros (the default) make a centre-line frame.
        shear: Timoshenko shear deformation (shear factor 5/6) instead of Euler-Bernoulli.
        strip: the wide-strip moment-curvature law (fe.strip) in members deep enough for it.
    The defaults are the classic centre-line Euler-Bernoulli frame; build_frame turns the rest on.
    """

    nodes: np.ndarray
    elements: np.ndarray
    thickness: np.ndarray
    depth: float
    front: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    base: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    offsets: np.ndarray | None = None
    shear: bool = False
    strip: bool = False

    def __post_init__(self) -> None:
        nodes = np.asarray(self.nodes, dtype=float)
        elements = np.asarray(self.elements)
        thickness = np.asarray(self.thickness, dtype=float)
        if nodes.ndim != 2 or nodes.shape[1] != 2 or len(nodes) < 2:
            raise ValueError(f"nodes of shape {nodes.shape}: expected (n, 2) with n >= 2")
        if not np.all(np.isfinite(nodes)):
            raise ValueError("nodes contain NaN or infinite coordinates")
        if elements.ndim != 2 or elements.shape[1] != 2 or len(elements) < 1:
            raise ValueError(f"elements of shape {elements.shape}: expected (m, 2) with m >= 1")
        if not np.issubdtype(elements.dtype, np.integer):
            raise ValueError(f"elements of dtype {elements.dtype}: node ids must be integers")
        if elements.min() < 0 or elements.max() >= len(nodes):
            raise ValueError(f"elements refer to node ids outside [0, {len(nodes) - 1}]")
        if thickness.shape != (len(elements),):
            raise ValueError(f"thickness of shape {thickness.shape}: expected ({len(elements)},), one per element")
        if not np.all(np.isfinite(thickness) & (thickness > 0)):
            raise ValueError("thickness must be finite and > 0 mm for every element")
        lengths = np.linalg.norm(nodes[elements[:, 1]] - nodes[elements[:, 0]], axis=1)
        if np.any(lengths <= 0):
            raise ValueError(f"elements {np.flatnonzero(lengths <= 0).tolist()} have zero length")
        depth = _finite("depth", self.depth, "mm")
        if depth <= 0:
            raise ValueError(f"depth = {depth} mm: must be > 0")
        front = np.asarray(self.front, dtype=int).reshape(-1)
        base = np.asarray(self.base, dtype=int).reshape(-1)
        for name, ids in (("front", front), ("base", base)):
            if ids.size and (ids.min() < 0 or ids.max() >= len(nodes)):
                raise ValueError(f"{name} refers to node ids outside [0, {len(nodes) - 1}]")
        offsets = np.zeros((len(elements), 2)) if self.offsets is None else np.asarray(self.offsets, dtype=float)
        if offsets.shape != (len(elements), 2):
            raise ValueError(f"offsets of shape {offsets.shape}: expected ({len(elements)}, 2), two ends per element")
        if not np.all(np.isfinite(offsets) & (offsets >= 0)):
            raise ValueError("offsets must be finite and >= 0 mm")
        short = np.flatnonzero(offsets.sum(axis=1) > 0.9 * lengths)
        if short.size:
            raise ValueError(f"elements {short.tolist()}: rigid end zones cover more than 90% of the element")
        for name in ("shear", "strip"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ValueError(f"{name} = {getattr(self, name)!r}: must be True or False")
        object.__setattr__(self, "offsets", offsets)
        object.__setattr__(self, "shear", bool(self.shear))
        object.__setattr__(self, "strip", bool(self.strip))
        object.__setattr__(self, "nodes", nodes)
        object.__setattr__(self, "elements", elements.astype(np.int64))
        object.__setattr__(self, "thickness", thickness)
        object.__setattr__(self, "depth", depth)
        object.__setattr__(self, "front", front)
        object.__setattr__(self, "base", base)

    @property
    def lengths(self) -> np.ndarray:
        """(m,) undeformed element lengths, mm."""
        return np.linalg.norm(self.nodes[self.elements[:, 1]] - self.nodes[self.elements[:, 0]], axis=1)

    @property
    def front_elements(self) -> np.ndarray:
        """(k,) element ids joining consecutive front-flank nodes, base to tip."""
        pos = np.full(len(self.nodes), -1)
        pos[self.front] = np.arange(len(self.front))
        i, j = pos[self.elements[:, 0]], pos[self.elements[:, 1]]
        is_front = (i >= 0) & (j >= 0) & (np.abs(i - j) == 1)
        ids = np.flatnonzero(is_front)
        return ids[np.argsort(np.minimum(i[ids], j[ids]))]


def rib_heights(design: FinRayDesign, geometry: FingerGeometry) -> np.ndarray:
    """(n,) heights of the ribs on the front flank, mm; ValueError when none fits."""
    top = geometry.L - geometry.tip_margin
    n = math.floor(top / design.h + 1e-9)
    if n < 1:
        raise ValueError(f"h = {design.h} mm: no rib fits below L - tip_margin = {top} mm; h must be in (a, {top}]")
    return design.h * np.arange(1, n + 1)


def build_frame(design: FinRayDesign, geometry: FingerGeometry | None = None) -> Frame:
    """Mesh a fin-ray finger into beam elements.

    Each flank stretch between joints and each rib gets ceil(length / element_size) equal elements,
    so rib ends share nodes with the flanks. With geometry.joints, the elements that meet at a
    rib-flank joint get rigid end zones there (`joint_offset`); geometry.shear and geometry.strip
    pass on to the Frame; `geometry.classic()` gives the centre-line Euler-Bernoulli frame.

    Args:
        design: rib thickness, spacing and angle.
        geometry: finger dimensions and frame model; DESIGN.md's defaults when None.
    Returns:
        Frame with front = front-flank node ids base to tip and base = both flank roots.
    """
    g = geometry or FingerGeometry()
    front_y = rib_heights(design, g)
    slope = g.W / g.L  # back flank: x = -W (1 - y / L)
    # A rib leaves the front flank at (0, y_k) and runs back at rib_angle until it meets the back flank.
    denom = math.cos(design.rib_angle) - slope * math.sin(design.rib_angle)
    run = g.W * (1 - front_y / g.L) / denom
    back_y = front_y - run * math.sin(design.rib_angle)
    if np.any(back_y <= 0) or np.any(back_y >= g.L):
        raise ValueError(f"rib_angle = {design.rib_angle} rad: the lowest rib would meet the back flank outside (0, L)")

    points: list[np.ndarray] = []
    elements: list[tuple[int, int]] = []
    thickness: list[float] = []
    offsets: list[list[float]] = []

    def node(p: tuple[float, float]) -> int:
        points.append(np.asarray(p, dtype=float))
        return len(points) - 1

    def mesh_line(i0: int, i1: int, t: float, zones: tuple[float, float] = (0.0, 0.0)) -> list[int]:
        """Beam chain i0 -> i1 with equal elements, rigid zones at its two ends; its node ids."""
        p0, p1 = points[i0], points[i1]
        n_el = max(1, math.ceil(np.linalg.norm(p1 - p0) / g.element_size - 1e-9))
        chain = [i0] + [node(p0 + s * (p1 - p0)) for s in np.arange(1, n_el) / n_el] + [i1]
        elements.extend(zip(chain[:-1], chain[1:]))
        thickness.extend([t] * n_el)
        ends = [[0.0, 0.0] for _ in range(n_el)]
        ends[0][0], ends[-1][1] = zones
        offsets.extend(ends)
        return chain

    def zone(along: tuple[int, int], across: tuple[int, int], width: float) -> float:
        return (
            joint_offset(points[along[1]] - points[along[0]], points[across[1]] - points[across[0]], width, g)
            if g.joints
            else 0.0
        )

    # Joints first (so ribs and flanks share them), then the members between them.
    front_joints = [node((0.0, 0.0))] + [node((0.0, y)) for y in front_y]
    tip = node((0.0, g.L))
    back_joints = [node((-g.W, 0.0))] + [node((-g.W * (1 - y / g.L), y)) for y in back_y]
    rib_of: dict[int, tuple[int, int]] = {}  # joint node -> its rib's (back, front) nodes
    for back_node, front_node in zip(back_joints[1:], front_joints[1:]):
        rib_of[back_node] = rib_of[front_node] = (back_node, front_node)

    def flank_zones(i0: int, i1: int) -> tuple[float, float]:
        return tuple(zone((i0, i1), rib_of[k], design.a) if k in rib_of else 0.0 for k in (i0, i1))  # type: ignore[return-value]

    front_chain: list[int] = []
    for i0, i1 in zip(front_joints, front_joints[1:] + [tip]):
        front_chain.extend(mesh_line(i0, i1, g.t, flank_zones(i0, i1))[:-1])
    front_chain.append(tip)
    back_order = [back_joints[0]] + [back_joints[k + 1] for k in np.argsort(back_y)] + [tip]
    for i0, i1 in zip(back_order[:-1], back_order[1:]):
        mesh_line(i0, i1, g.t, flank_zones(i0, i1))
    back_line, front_line = (back_joints[0], tip), (front_joints[0], tip)
    for back_node, front_node in zip(back_joints[1:], front_joints[1:]):
        rib = (back_node, front_node)
        mesh_line(back_node, front_node, design.a, (zone(rib, back_line, g.t), zone(rib, front_line, g.t)))

    return Frame(
        nodes=np.vstack(points),
        elements=np.array(elements, dtype=np.int64),
        thickness=np.array(thickness),
        depth=g.b,
        front=np.array(front_chain),
        base=np.array([front_joints[0], back_joints[0]]),
        offsets=np.array(offsets),
        shear=g.shear,
        strip=g.strip,
    )


def joint_offset(along: np.ndarray, across: np.ndarray, width: float, geometry: FingerGeometry) -> float:
    """Rigid end zone (mm) of a member where it meets another member of thickness `width`.

    The members overlap over the other's half-width, measured along this member's axis:
    (width / 2) / sin(angle between them). Of that overlap, the material near the other's
    centre line is held rigid and the rest flexes partly (the corners round the stress off), so
    the zone is geometry.joint_zone of the overlap, one rule for every design.

    Args:
        along: (2,) direction of this member; across: (2,) direction of the other member.
        width: the other member's thickness, mm.
    """
    sine = abs(float(along[0] * across[1] - along[1] * across[0])) / float(
        np.linalg.norm(along) * np.linalg.norm(across)
    )
    return geometry.joint_zone * 0.5 * width / sine

"""Fin-ray finger geometry: a design (a, h) and finger dimensions -> a plane beam frame.

Finger frame: the base lies on y = 0, the front (contact) flank runs from (0, 0) to the tip (0, L),
the back flank from (-W, 0) to the tip, and ribs join the two flanks rigidly at heights k*h.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["FinRayDesign", "FingerGeometry", "Frame", "build_frame"]


def _finite(name: str, value: float, unit: str) -> float:
    if not isinstance(value, (int, float, np.floating, np.integer)) or not math.isfinite(value):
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
    """

    L: float = 100.0
    W: float = 30.0
    t: float = 1.5
    b: float = 20.0
    tip_margin: float = 5.0
    element_size: float = 2.5

    def __post_init__(self) -> None:
        for key in ("L", "W", "t", "b", "element_size"):
            value = _finite(key, getattr(self, key), "mm")
            if value <= 0:
                raise ValueError(f"{key} = {value} mm: must be > 0")
        margin = _finite("tip_margin", self.tip_margin, "mm")
        if not 0 <= margin < self.L:
            raise ValueError(f"tip_margin = {margin} mm: must be in [0, L) = [0, {self.L})")
        if self.t >= self.W:
            raise ValueError(f"t = {self.t} mm: flank thickness must be below the base width W = {self.W}")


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
    """

    nodes: np.ndarray
    elements: np.ndarray
    thickness: np.ndarray
    depth: float
    front: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    base: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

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
        raise ValueError(
            f"h = {design.h} mm: no rib fits below L - tip_margin = {top} mm; h must be in (a, {top}]"
        )
    return design.h * np.arange(1, n + 1)


def build_frame(design: FinRayDesign, geometry: FingerGeometry | None = None) -> Frame:
    """Mesh a fin-ray finger into beam elements.

    Each flank stretch between joints and each rib gets ceil(length / element_size) equal elements,
    so rib ends share nodes with the flanks.

    Args:
        design: rib thickness, spacing and angle.
        geometry: finger dimensions; DESIGN.md's defaults when None.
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
        raise ValueError(
            f"rib_angle = {design.rib_angle} rad: the lowest rib would meet the back flank outside (0, L)"
        )

    points: list[np.ndarray] = []
    elements: list[tuple[int, int]] = []
    thickness: list[float] = []

    def node(p: tuple[float, float]) -> int:
        points.append(np.asarray(p, dtype=float))
        return len(points) - 1

    def mesh_line(i0: int, i1: int, t: float) -> list[int]:
        """Beam chain i0 -> i1 with equal elements; returns its node ids in order."""
        p0, p1 = points[i0], points[i1]
        n_el = max(1, math.ceil(np.linalg.norm(p1 - p0) / g.element_size - 1e-9))
        chain = [i0] + [node(p0 + s * (p1 - p0)) for s in np.arange(1, n_el) / n_el] + [i1]
        elements.extend(zip(chain[:-1], chain[1:]))
        thickness.extend([t] * n_el)
        return chain

    # Joints first (so ribs and flanks share them), then the members between them.
    front_joints = [node((0.0, 0.0))] + [node((0.0, y)) for y in front_y]
    tip = node((0.0, g.L))
    back_joints = [node((-g.W, 0.0))] + [node((-g.W * (1 - y / g.L), y)) for y in back_y]

    front_chain: list[int] = []
    for i0, i1 in zip(front_joints, front_joints[1:] + [tip]):
        front_chain.extend(mesh_line(i0, i1, g.t)[:-1])
    front_chain.append(tip)
    back_order = [back_joints[0]] + [back_joints[k + 1] for k in np.argsort(back_y)] + [tip]
    for i0, i1 in zip(back_order[:-1], back_order[1:]):
        mesh_line(i0, i1, g.t)
    for back_node, front_node in zip(back_joints[1:], front_joints[1:]):
        mesh_line(back_node, front_node, design.a)

    return Frame(
        nodes=np.vstack(points),
        elements=np.array(elements, dtype=np.int64),
        thickness=np.array(thickness),
        depth=g.b,
        front=np.array(front_chain),
        base=np.array([front_joints[0], back_joints[0]]),
    )

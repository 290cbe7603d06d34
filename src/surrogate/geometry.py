"""Fin-ray finger geometry: a design (a, h) and finger dimensions -> a plane beam frame.

Finger frame: the base lies on y = 0, the front (contact) flank runs from (0, 0) to the tip (0, L),
the back flank from (-W, 0) to the tip, and ribs join the two flanks rigidly at heights k*h.
"""

from __future__ import annotations

import math

import numpy as np

from .finger import MIN_ELEMENT_SIZE, FingerGeometry, FinRayDesign
from .frame import Frame

__all__ = ["FinRayDesign", "FingerGeometry", "Frame", "build_frame", "joint_offset", "MIN_ELEMENT_SIZE"]


def rib_heights(design: FinRayDesign, geometry: FingerGeometry) -> np.ndarray:
    """(n,) heights of the ribs on the front flank, mm; ValueError when none fits."""
    top = geometry.L - geometry.tip_margin
    n = math.floor(top / design.h + 1e-9)
    if n < 1:
        raise ValueError(f"h = {design.h} mm: no rib fits below L - tip_margin = {top} mm; h must be in (a, {top}]")
    return design.h * np.arange(1, n + 1)


def _back_heights(design: FinRayDesign, g: FingerGeometry, front_y: np.ndarray) -> np.ndarray:
    """(n,) heights where the ribs leaving the front flank at front_y meet the back flank, mm."""
    slope = g.W / g.L  # back flank: x = -W (1 - y / L)
    # A rib leaves the front flank at (0, y_k) and runs back at rib_angle until it meets the back flank.
    denom = math.cos(design.rib_angle) - slope * math.sin(design.rib_angle)
    run = g.W * (1 - front_y / g.L) / denom
    back_y = front_y - run * math.sin(design.rib_angle)
    if np.any(back_y <= 0) or np.any(back_y >= g.L):
        raise ValueError(f"rib_angle = {design.rib_angle} rad: the lowest rib would meet the back flank outside (0, L)")
    return back_y


class _Mesh:
    """The nodes and beam elements of a frame as they are laid down, with each element's section and end zones.

    Nodes are kept as (x, y) float pairs, not arrays: a frame has a few hundred, laid down a few
    at a time, and every simulation builds its own.
    """

    def __init__(self, geometry: FingerGeometry) -> None:
        self.g = geometry
        self.points: list[tuple[float, float]] = []
        self.elements: list[tuple[int, int]] = []
        self.thickness: list[float] = []
        self.offsets: list[list[float]] = []

    def node(self, p: tuple[float, float]) -> int:
        self.points.append((float(p[0]), float(p[1])))
        return len(self.points) - 1

    def line(self, i0: int, i1: int, t: float, zones: tuple[float, float] = (0.0, 0.0)) -> list[int]:
        """Beam chain i0 -> i1 with equal elements, rigid zones at its two ends; its node ids."""
        (x0, y0), (x1, y1) = self.points[i0], self.points[i1]
        dx, dy = x1 - x0, y1 - y0
        n_el = max(1, math.ceil(math.sqrt(dx * dx + dy * dy) / self.g.element_size - 1e-9))
        first = len(self.points)
        self.points.extend((x0 + k / n_el * dx, y0 + k / n_el * dy) for k in range(1, n_el))  # the inner nodes
        chain = [i0, *range(first, len(self.points)), i1]
        self.elements.extend(zip(chain[:-1], chain[1:]))
        self.thickness.extend([t] * n_el)
        ends = [[0.0, 0.0] for _ in range(n_el)]
        ends[0][0], ends[-1][1] = zones
        self.offsets.extend(ends)
        return chain

    def zone(self, along: tuple[int, int], across: tuple[int, int], width: float) -> float:
        """Rigid end zone (mm) of the member along `along` where it meets `across` (node pairs), 0 without joints."""
        if not self.g.joints:
            return 0.0
        (ax0, ay0), (ax1, ay1) = self.points[along[0]], self.points[along[1]]
        (bx0, by0), (bx1, by1) = self.points[across[0]], self.points[across[1]]
        return joint_offset((ax1 - ax0, ay1 - ay0), (bx1 - bx0, by1 - by0), width, self.g)

    def frame(self, front: np.ndarray, base: np.ndarray) -> Frame:
        return Frame(
            nodes=np.array(self.points),
            elements=np.array(self.elements, dtype=np.int64),
            thickness=np.array(self.thickness),
            depth=self.g.b,
            front=front,
            base=base,
            offsets=np.array(self.offsets),
            shear=self.g.shear,
            strip=self.g.strip,
        )


def _mesh_flanks(
    mesh: _Mesh, a: float, front_joints: list[int], back_joints: list[int], back_y: np.ndarray, tip: int
) -> list[int]:
    """Mesh both flanks between their joints (rigid zones where a rib of thickness a meets them); the front chain."""
    g = mesh.g
    rib_of: dict[int, tuple[int, int]] = {}  # joint node -> its rib's (back, front) nodes
    for back_node, front_node in zip(back_joints[1:], front_joints[1:]):
        rib_of[back_node] = rib_of[front_node] = (back_node, front_node)

    def flank_zones(i0: int, i1: int) -> tuple[float, float]:
        return tuple(mesh.zone((i0, i1), rib_of[k], a) if k in rib_of else 0.0 for k in (i0, i1))  # type: ignore[return-value]

    front_chain: list[int] = []
    for i0, i1 in zip(front_joints, front_joints[1:] + [tip]):
        front_chain.extend(mesh.line(i0, i1, g.t, flank_zones(i0, i1))[:-1])
    front_chain.append(tip)
    back_order = [back_joints[0]] + [back_joints[k + 1] for k in np.argsort(back_y)] + [tip]
    for i0, i1 in zip(back_order[:-1], back_order[1:]):
        mesh.line(i0, i1, g.t, flank_zones(i0, i1))
    return front_chain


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
    back_y = _back_heights(design, g, front_y)
    mesh = _Mesh(g)
    # Joints first (so ribs and flanks share them), then the members between them.
    front_joints = [mesh.node((0.0, 0.0))] + [mesh.node((0.0, y)) for y in front_y]
    tip = mesh.node((0.0, g.L))
    back_joints = [mesh.node((-g.W, 0.0))] + [mesh.node((-g.W * (1 - y / g.L), y)) for y in back_y]
    front_chain = _mesh_flanks(mesh, design.a, front_joints, back_joints, back_y, tip)
    back_line, front_line = (back_joints[0], tip), (front_joints[0], tip)
    for back_node, front_node in zip(back_joints[1:], front_joints[1:]):
        rib = (back_node, front_node)
        mesh.line(back_node, front_node, design.a, (mesh.zone(rib, back_line, g.t), mesh.zone(rib, front_line, g.t)))
    return mesh.frame(front=np.array(front_chain), base=np.array([front_joints[0], back_joints[0]]))


def joint_offset(
    along: np.ndarray | tuple[float, float],
    across: np.ndarray | tuple[float, float],
    width: float,
    geometry: FingerGeometry,
) -> float:
    """Rigid end zone (mm) of a member where it meets another member of thickness `width`.

    The members overlap over the other's half-width, measured along this member's axis:
    (width / 2) / sin(angle between them). Of that overlap, the material near the other's
    centre line is held rigid and the rest flexes partly (the corners round the stress off), so
    the zone is geometry.joint_zone of the overlap, one rule for every design.

    Args:
        along: (2,) direction of this member; across: (2,) direction of the other member.
        width: the other member's thickness, mm.
    """
    ax, ay, bx, by = (float(v) for v in (along[0], along[1], across[0], across[1]))
    sine = abs(ax * by - ay * bx) / (math.hypot(ax, ay) * math.hypot(bx, by))
    return geometry.joint_zone * 0.5 * width / sine

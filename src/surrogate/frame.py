"""A plane frame of beams (nodes, elements, sections, flank ids): what the FE solves, by hand or from build_frame."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._checks import finite_number

__all__ = ["Frame"]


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
        if not finite_number(self.depth):
            raise ValueError(f"depth = {self.depth!r} mm: must be a finite number")
        depth = float(self.depth)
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

"""The chosen finger, ready to print: its plane profile as DXF and an extruded, watertight STL.

The profile is the union of the frame's members drawn with their thickness (flanks t, ribs a),
cut flat at the base y = 0; the STL extrudes it by the depth b. Units: mm, coordinates rounded to
0.01 mm.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .geometry import FingerGeometry, FinRayDesign, rib_heights

__all__ = ["finger_profile", "export_dxf", "export_stl", "export"]

DECIMALS = 2  # 0.01 mm


MIN_PRINTABLE_RIB = 0.4  # mm: one extrusion line of the common 0.4 mm nozzle, the design box's floor


def finger_profile(design: FinRayDesign, geometry: FingerGeometry | None = None):  # shapely Polygon
    """The finger's plane profile as a shapely Polygon (mm): outer boundary and the cells between ribs."""
    from shapely import set_precision
    from shapely.geometry import LineString, box
    from shapely.ops import unary_union

    g = geometry or FingerGeometry()
    front_y = rib_heights(design, g)
    import math

    slope = g.W / g.L
    run = g.W * (1 - front_y / g.L) / (math.cos(design.rib_angle) - slope * math.sin(design.rib_angle))
    back_y = front_y - run * math.sin(design.rib_angle)
    # Both flanks as one chain through the tip, so the tip joint is rounded, not notched.
    flanks = LineString([(0.0, -g.t), (0.0, g.L), (-g.W - g.t * slope, -g.t)]).buffer(
        g.t / 2, cap_style="flat", join_style="round"
    )
    ribs = [
        LineString([(-g.W * (1 - yb / g.L), yb), (0.0, yf)]).buffer(design.a / 2, cap_style="flat")
        for yf, yb in zip(front_y, back_y)
    ]
    shape = unary_union([flanks, *ribs]).intersection(box(-2 * g.W, 0.0, 2 * g.t, 2 * g.L))
    if shape.geom_type != "Polygon":
        raise ValueError(f"design {design}: the profile falls apart into {shape.geom_type}; check the geometry")
    return set_precision(shape, 10.0**-DECIMALS)


def export_dxf(design: FinRayDesign, path: str | Path, geometry: FingerGeometry | None = None) -> Path:
    """Write the profile as closed LWPOLYLINEs (outer boundary, then each cell) in a DXF, mm."""
    import ezdxf
    from ezdxf import units

    poly = finger_profile(design, geometry)
    doc = ezdxf.new("R2010")
    doc.units = units.MM
    msp = doc.modelspace()
    for ring, layer in [(poly.exterior, "OUTLINE")] + [(r, "CELLS") for r in poly.interiors]:
        pts = np.round(np.asarray(ring.coords)[:-1], DECIMALS)
        msp.add_lwpolyline(pts.tolist(), close=True, dxfattribs={"layer": layer})
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    doc.saveas(out)
    return out


def export_stl(design: FinRayDesign, path: str | Path, geometry: FingerGeometry | None = None) -> Path:
    """Write the profile extruded by the depth b as a watertight binary STL, mm."""
    import trimesh

    g = geometry or FingerGeometry()
    mesh = trimesh.creation.extrude_polygon(finger_profile(design, g), g.b)
    if not mesh.is_watertight:
        raise ValueError(f"design {design}: the extruded finger is not watertight")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    mesh.export(out, file_type="stl")
    return out


def export(
    design: FinRayDesign, path: str | Path, *, fmt: str | None = None, geometry: FingerGeometry | None = None
) -> Path:
    """Export as DXF or STL, by `fmt` or the file's suffix; ValueError for a design thinner than
    MIN_PRINTABLE_RIB, which a printer lays down as nothing or as a broken line."""
    if design.a < MIN_PRINTABLE_RIB:
        raise ValueError(
            f"a = {design.a:g} mm: ribs thinner than {MIN_PRINTABLE_RIB} mm (one line of a 0.4 mm nozzle) do not print"
        )
    kind = (fmt or Path(path).suffix.lstrip(".")).lower()
    if kind == "dxf":
        return export_dxf(design, path, geometry)
    if kind == "stl":
        return export_stl(design, path, geometry)
    raise ValueError(f"format = {kind!r} (from {path}): must be dxf or stl")

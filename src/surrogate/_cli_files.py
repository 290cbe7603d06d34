"""`surrogate export` and `surrogate fit`: a finger to a CAD file, and a scanned object to a superquadric."""

from __future__ import annotations

import argparse
import json
import sys

from ._cli_base import _subparser
from .geometry import FinRayDesign


def _export(args: argparse.Namespace) -> int:
    from .export import export

    out = export(FinRayDesign(args.a, args.h), args.out, fmt=args.format)
    print(f"wrote {out} (a = {args.a:g} mm, h = {args.h:g} mm)")
    return 0


def _fit(args: argparse.Namespace) -> int:
    from .fitting import fit_file

    fit = fit_file(args.path, grasp_axis=args.grasp_axis, mesh=True if args.mesh else None)
    s = fit.shape
    out = {
        "a1": s.a1,
        "a2": s.a2,
        "e2": s.e2,
        "e1": s.e1,
        "a3": s.a3,
        "centre": fit.centre.tolist(),
        "rotation": fit.rotation.tolist(),
        "residual_mm": fit.residual,
        "inliers": int(fit.inliers.sum()),
    }
    json.dump(out, sys.stdout, indent=2)
    sys.stdout.write("\n")
    return 0


def add_export_parser(sub) -> None:
    """The `export` subcommand and its options."""
    exp = _subparser(sub, "export", "write a finger as DXF (profile) or STL (extruded, watertight), mm")
    exp.add_argument("--a", type=float, required=True, help="rib thickness, mm")
    exp.add_argument("--h", type=float, required=True, help="rib spacing, mm")
    exp.add_argument("--format", choices=("dxf", "stl"), help="default: from the file's suffix")
    exp.add_argument("out", help="output file (.dxf or .stl)")
    exp.set_defaults(run=_export)


def add_fit_parser(sub) -> None:
    """The `fit` subcommand and its options."""
    fit = _subparser(sub, "fit", "fit a superquadric to a point file (.npy, .xyz, .ply) or a mesh (.stl, .obj, .ply)")
    fit.add_argument("path", help="the point file or mesh, mm")
    fit.add_argument(
        "--mesh",
        action="store_true",
        help="sample a mesh's surface and fit in 3D (the default for .stl and .obj; a .ply is points without it)",
    )
    fit.add_argument(
        "--grasp-axis",
        type=int,
        choices=(0, 1, 2),
        help="axis (0, 1, 2 = x, y, z) of a mesh or a 3D point cloud normal to the grasp plane, the object's "
        "height (default 2): the fit starts its height along it (a box fits as well on any axis)",
    )
    fit.set_defaults(run=_fit)

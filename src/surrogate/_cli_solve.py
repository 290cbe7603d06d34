"""`surrogate solve`: one FE grasp from the shell, printed as a table or JSON, optionally drawn."""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from ._cli_base import _subparser
from .geometry import FingerGeometry, FinRayDesign
from .objects import Superquadric
from .simulate import simulate_grasp

UNITS = {
    "force": "N",
    "contact_force": "N",
    "base_displacement": "mm",
    "max_deflection": "mm",
    "max_stress": "MPa",
    "contact_length": "mm",
    "max_penetration": "mm",
    "wall_time": "s",
}


def _solve(args: argparse.Namespace) -> int:
    design = FinRayDesign(args.a, args.h)
    obj = Superquadric(args.a1, args.a2, args.e2)
    geometry = FingerGeometry(element_size=args.element_size)
    if args.classic:
        geometry = geometry.classic()
    result = simulate_grasp(design, obj, args.force, geometry=geometry, keep_state=args.plot is not None, gap=args.gap)
    if args.plot:
        from .plotting import plot_grasp

        plot_grasp(
            result,
            obj,
            args.plot,
            title=f"a = {args.a} mm, h = {args.h} mm, object {args.a1} x {args.a2}, e2 = {args.e2}",
        )
    fields = _fields(result)
    if args.json:
        fields["flank"] = np.round(result.flank, 6).tolist()
        json.dump(
            {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in fields.items()},
            sys.stdout,
            indent=2,
        )
        sys.stdout.write("\n")
    else:
        _print_table(fields, args.plot)
    return 0


def _fields(result) -> dict:
    """The printed scalars of a GraspResult, in print order."""
    return {
        "status": result.status,
        "reason": result.reason,
        "force": result.force,
        "contact_force": result.contact_force,
        "base_displacement": result.base_displacement,
        "max_deflection": result.max_deflection,
        "max_stress": result.max_stress,
        "contact_length": result.contact_length,
        "quality": result.quality,
        "raw_winding": result.raw_winding,
        "max_penetration": result.max_penetration,
        "iterations": result.iterations,
        "wall_time": result.wall_time,
    }


def _print_table(fields: dict, plot: str | None) -> None:
    """One `name value unit` line per field (an empty reason left out), then the plot's path."""
    for key, value in fields.items():
        if key == "reason" and not value:
            continue
        text = f"{value:.6g}" if isinstance(value, float) else str(value)
        print(f"{key:18s} {text} {UNITS.get(key, '')}".rstrip())
    if plot:
        print(f"{'plot':18s} {plot}")


def add_solve_parser(sub) -> None:
    """The `solve` subcommand and its options."""
    solve = _subparser(sub, "solve", "simulate one grasp with the FE model (TPU 95A)")
    solve.add_argument("--a", type=float, required=True, help="rib thickness, mm")
    solve.add_argument("--h", type=float, required=True, help="rib spacing, mm")
    solve.add_argument("--force", type=float, required=True, help="grasp (closing) force, N")
    solve.add_argument("--a1", type=float, required=True, help="object half-size along the closing direction, mm")
    solve.add_argument("--a2", type=float, required=True, help="object half-size along the finger, mm")
    solve.add_argument(
        "--e2", type=float, default=1.0, help="superellipse exponent in [0.02, 2] (1 ellipse, ->0.02 box)"
    )
    solve.add_argument("--gap", type=float, default=1.0, help="initial clearance to the object, mm (default 1)")
    solve.add_argument(
        "--element-size",
        type=float,
        default=FingerGeometry.element_size,
        help=f"beam element length, mm (default {FingerGeometry.element_size:g})",
    )
    solve.add_argument(
        "--classic",
        action="store_true",
        help="the classic centre-line Euler-Bernoulli frame (no joint zones, shear or strip law), to compare",
    )
    solve.add_argument("--json", action="store_true", help="print the result as JSON, flank included")
    solve.add_argument("--plot", metavar="OUT.png", help="save a picture of the grasp")
    solve.set_defaults(run=_solve)

"""The `surrogate` command: one FE grasp, a design choice, CAD export and object fitting from the shell."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

import numpy as np

from ._version import __version__
from .geometry import FingerGeometry, FinRayDesign
from .objects import Superquadric
from .simulate import simulate_grasp

EDGE_OF_COLLAPSE = 0.99  # P(feasible) below which `design` suggests --verify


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
    fields = {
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
    if args.json:
        fields["flank"] = np.round(result.flank, 6).tolist()
        json.dump(
            {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in fields.items()},
            sys.stdout,
            indent=2,
        )
        sys.stdout.write("\n")
    else:
        units = {
            "force": "N",
            "contact_force": "N",
            "base_displacement": "mm",
            "max_deflection": "mm",
            "max_stress": "MPa",
            "contact_length": "mm",
            "max_penetration": "mm",
            "wall_time": "s",
        }
        for key, value in fields.items():
            if key == "reason" and not value:
                continue
            text = f"{value:.6g}" if isinstance(value, float) else str(value)
            print(f"{key:18s} {text} {units.get(key, '')}".rstrip())
        if args.plot:
            print(f"{'plot':18s} {args.plot}")
    return 0


def _design(args: argparse.Namespace) -> int:
    import warnings

    from .select import NoFeasibleDesign, load_selector_model, predict_design

    if args.object is not None:
        obj = args.object  # a library name or alias, or a point or mesh file predict_design fits
    elif None not in (args.a1, args.a2):
        obj = {"name": "object", "a1": args.a1, "a2": args.a2, "e2": args.e2}
    else:
        raise ValueError("give --object NAME (see data/objects/ycb.csv) or --a1 and --a2 (mm) [--e2]")
    if (args.force is None) == (args.force_band is None):
        raise ValueError("give --force N or --force-band LO HI (N), one of them")
    force = args.force if args.force is not None else tuple(args.force_band)
    constraints = {k: v for k, v in (("max_stress", args.max_stress), ("margin", args.margin)) if v is not None}
    space = None
    if args.a_range or args.h_range:  # a box of the user's own inside the model's, the rest from the model
        box = load_selector_model(args.model)[1].get("input_ranges", {}).get("design", {})
        space = {"a": args.a_range or box.get("a"), "h": args.h_range or box.get("h")}
    if args.pareto:
        return _pareto(args, obj, force, space)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            choice = predict_design(
                obj,
                force,
                model=args.model,
                design_space=space,
                constraints=constraints or None,
                risk=args.risk,
                min_feasible=args.min_feasible,
                verify=args.verify,
                top_k=args.top_k,
                threads=args.threads,
            )
        except NoFeasibleDesign as err:
            sys.stderr.write(f"surrogate design: {err}\n")
            return 1
    for w in caught:
        sys.stderr.write(f"warning: {w.message}\n")
    out = {
        "object": choice.objects[0],
        "force": list(force) if isinstance(force, tuple) else force,
        "a": choice.a,
        "h": choice.h,
        "verified": choice.verified,
        "quality": choice.quality,
        "quality_std": choice.quality_std,
        "feasible_prob": choice.feasible_prob,
        "max_stress": choice.max_stress,
        "contact_force": choice.contact_force,
        "in_distribution": choice.in_distribution,
        "reasons": choice.reasons,
        "model": choice.model,
        "latency_ms": round(choice.latency_s * 1e3, 2),
        "alternatives": choice.alternatives.to_dict("records"),
    }
    if args.verify:
        out["fe_quality"] = choice.fe_choice["fe_quality"]
        out["surrogate_pick"] = choice.surrogate_pick
        out["fe"] = choice.fe.to_dict("records")
    drawn = None
    if args.plot:
        from .plotting import plot_grasp
        from .queries import physics, resolve_objects

        obj_sq = resolve_objects(obj)[0][1]
        material, geometry, grasp = physics(load_selector_model(args.model)[1])
        drawn = simulate_grasp(
            FinRayDesign(choice.a, choice.h),
            obj_sq,
            max(choice.forces),  # a band's top: where it must hold
            material=material,
            geometry=geometry,
            keep_state=True,
            **grasp,
        )
        plot_grasp(
            drawn,
            obj_sq,
            args.plot,
            title=f"{choice.objects[0]} at {max(choice.forces):g} N: a = {choice.a:g} mm, h = {choice.h:g} mm (FE)",
        )
        out["plot"] = {
            "path": args.plot,
            "status": drawn.status,
            "fe_quality": drawn.quality,
            "max_stress": drawn.max_stress,
            "contact_force": drawn.contact_force,
        }
    if args.export:
        from .export import export

        out["export"] = str(export(FinRayDesign(choice.a, choice.h), args.export))
    if args.json:
        json.dump(out, sys.stdout, indent=2, default=float)
        sys.stdout.write("\n")
        return 0
    checked = " (FE-verified)" if choice.verified else ""
    at = f"{force[0]:g}-{force[1]:g} N" if isinstance(force, tuple) else f"{force:g} N"
    print(f"{out['object']} at {at}: print a = {choice.a:g} mm, h = {choice.h:g} mm{checked}")
    if choice.verified:
        print(f"  FE w_G {choice.fe_choice['fe_quality']:.4f}, the grasp holds")
    print(
        f"  predicted w_G {choice.quality:.4f} +- {choice.quality_std:.4f}, P(feasible) "
        f"{choice.feasible_prob:.3f}, "
        f"max stress {choice.max_stress:.2f} MPa ({out['latency_ms']} ms)"
    )
    if choice.verified and (choice.surrogate_pick["a"], choice.surrogate_pick["h"]) != (choice.a, choice.h):
        pick = choice.surrogate_pick
        print(
            f"  the surrogate alone picked a = {pick['a']:g} mm, h = {pick['h']:g} mm (predicted w_G "
            f"{pick['quality']:.4f}, P(feasible) {pick['feasible_prob']:.3f}); the FE table below says why not"
        )
    if not choice.in_distribution:
        print("  outside the training ranges: " + "; ".join(choice.reasons))
    if not args.verify and choice.feasible_prob < EDGE_OF_COLLAPSE:
        # The best designs sit at the edge of collapse: say what P(feasible) means for a print.
        print(
            f"  near the edge of collapse: the surrogate gives it about {1 - choice.feasible_prob:.0%} odds of "
            "over-shooting; "
            f"--verify checks the top {args.top_k} with the FE (well under a second)"
        )
    print(f"  model: {choice.model}")
    print("  alternatives (surrogate):")
    print(choice.alternatives.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    if args.verify:
        print("  FE check:")
        print(choice.fe[["a", "h", "status", "fe_quality", "surrogate_quality"]].to_string(index=False))
    if drawn is not None:
        print(
            f"  plot: {args.plot} (FE at {max(choice.forces):g} N: {drawn.status}, w_G {drawn.quality:.4f}, "
            f"max stress {drawn.max_stress:.2f} MPa, closing force {drawn.contact_force:.3g} N)"
        )
    return 0


def _pareto(args: argparse.Namespace, obj, force, space) -> int:
    """`surrogate design --pareto`: the non-dominated designs, as a table or JSON, and the plot."""
    from .pareto import pareto_designs
    from .select import NoFeasibleDesign, predict_design

    if isinstance(force, tuple):
        raise ValueError("--pareto takes one --force (a band's trade-offs are not defined)")
    front = pareto_designs(
        obj, force, model=args.model, verify=args.verify, risk=args.risk, min_feasible=args.min_feasible,
        design_space=space, threads=args.threads,
    )  # fmt: skip
    if front.empty:
        sys.stderr.write(f"surrogate design: no design in the box reaches P(feasible) >= {args.min_feasible:g}\n")
        return 1
    try:
        pick = predict_design(obj, force, model=args.model, design_space=space, risk=args.risk)
        chosen = (pick.a, pick.h)
    except NoFeasibleDesign:
        chosen = None
    if args.plot:
        from .plotting import plot_front

        name = obj if isinstance(obj, str) else "object"
        plot_front(front, args.plot, title=f"{name} at {force:g} N: trade-offs on the surrogate", chosen=chosen)
    if args.json:
        json.dump({"chosen": chosen, "front": front.to_dict("records")}, sys.stdout, indent=2, default=float)
        sys.stdout.write("\n")
        return 0
    print(f"{len(front)} non-dominated designs (w_G up, force margin up, stress / yield down); best w_G first:")
    print(front.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    if chosen is not None:
        print(f"predict_design's choice: a = {chosen[0]:g} mm, h = {chosen[1]:g} mm")
    if args.plot:
        print(f"plot: {args.plot}")
    return 0


def _export(args: argparse.Namespace) -> int:
    from .export import export

    out = export(FinRayDesign(args.a, args.h), args.out, fmt=args.format)
    print(f"wrote {out} (a = {args.a:g} mm, h = {args.h:g} mm)")
    return 0


def _fit(args: argparse.Namespace) -> int:
    from .fitting import fit_superquadric, from_mesh, load_points

    fit = from_mesh(args.path, grasp_axis=args.grasp_axis) if args.mesh else fit_superquadric(load_points(args.path))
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


EXAMPLES = {
    "solve": "surrogate solve --a 0.8 --h 10 --force 3 --a1 37.5 --a2 37.5 --e2 1 --plot grasp.png",
    "design": "surrogate design --object chips_can --force 3 --verify\n"
    "  surrogate design --a1 30 --a2 25 --e2 0.8 --force 2 --model models:/finray-surrogate@champion --json\n"
    "  surrogate design --object chips_can --force 3 --max-stress 4 --margin 1.3\n"
    "  surrogate design --object chips_can --force-band 1 3\n"
    "  surrogate design --object chips_can --force 3 --pareto --plot front.png",
    "export": "surrogate export --a 0.8 --h 10 finger.stl",
    "fit": "surrogate fit scan.ply   |   surrogate fit --mesh bottle.stl",
}


def _subparser(sub, name: str, text: str) -> argparse.ArgumentParser:
    return sub.add_parser(
        name,
        help=text,
        description=text[0].upper() + text[1:] + ".",
        epilog=f"example:\n  {EXAMPLES[name]}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="surrogate",
        description="Fin-ray finger design tools: the FE grasp simulator, the surrogate's design choice, "
        "CAD export and object fitting. `surrogate COMMAND --help` lists a command's options.",
        epilog="examples:\n" + "\n".join(f"  {e.splitlines()[0]}" for e in EXAMPLES.values()),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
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

    design = _subparser(sub, "design", "choose the finger to print for an object and a force (surrogate)")
    design.add_argument(
        "--object",
        help="a library object or alias (data/objects/ycb.csv), e.g. chips_can or pringles, or a point/mesh file",
    )
    design.add_argument("--a1", type=float, help="or the object's half-size along the closing direction, mm")
    design.add_argument("--a2", type=float, help="... and along the finger, mm")
    design.add_argument("--e2", type=float, default=1.0, help="... and its superellipse exponent (default 1)")
    design.add_argument("--force", type=float, help="grasp force, N")
    design.add_argument(
        "--force-band", type=float, nargs=2, metavar=("LO", "HI"), help="or a band of forces, N: best worst case"
    )
    design.add_argument("--max-stress", type=float, help="constraint: max stress at most this, MPa")
    design.add_argument("--margin", type=float, help="constraint: capacity at least this times the force")
    design.add_argument(
        "--pareto", action="store_true", help="list the trade-offs (w_G, force margin, stress) instead of one design"
    )
    design.add_argument(
        "--model",
        help="model folder or MLflow URI, e.g. models:/finray-surrogate@champion "
        "(default $SURROGATE_MODEL, else models/tpu95a of this project, from any directory)",
    )
    design.add_argument("--a-range", type=float, nargs=2, metavar=("LO", "HI"), help="rib thickness range, mm")
    design.add_argument("--h-range", type=float, nargs=2, metavar=("LO", "HI"), help="rib spacing range, mm")
    design.add_argument("--risk", type=float, default=1.0, help="weight of the ensemble std (default 1)")
    design.add_argument("--min-feasible", type=float, default=0.9, help="least P(not over-shot) (default 0.9)")
    design.add_argument("--top-k", type=int, default=5, help="alternatives to list and FE-check (default 5)")
    design.add_argument(
        "--verify", action="store_true", help="FE-check the alternatives and answer with the best that holds"
    )
    design.add_argument("--threads", type=int, default=1, help="torch threads of the search (default 1)")
    design.add_argument("--json", action="store_true", help="print JSON")
    design.add_argument("--plot", metavar="OUT.png", help="simulate the chosen finger with the FE and draw it")
    design.add_argument("--export", metavar="OUT.stl|OUT.dxf", help="write the chosen finger for printing")
    design.set_defaults(run=_design)

    exp = _subparser(sub, "export", "write a finger as DXF (profile) or STL (extruded, watertight), mm")
    exp.add_argument("--a", type=float, required=True, help="rib thickness, mm")
    exp.add_argument("--h", type=float, required=True, help="rib spacing, mm")
    exp.add_argument("--format", choices=("dxf", "stl"), help="default: from the file's suffix")
    exp.add_argument("out", help="output file (.dxf or .stl)")
    exp.set_defaults(run=_export)

    fit = _subparser(sub, "fit", "fit a superquadric to a point file (.npy, .xyz, .ply) or a mesh (.stl, .obj, .ply)")
    fit.add_argument("path", help="the point file or mesh, mm")
    fit.add_argument("--mesh", action="store_true", help="sample the mesh surface and fit in 3D")
    fit.add_argument("--grasp-axis", type=int, default=2, help="mesh axis normal to the grasp plane (default 2 = z)")
    fit.set_defaults(run=_fit)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = args.run(args)
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        # The reader closed the pipe (`surrogate solve ... --json | head`): nothing is wrong with the
        # result, so stop quietly; stdout goes to devnull so that the flush at exit cannot fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except ValueError as err:
        parser.exit(2, f"surrogate {args.command}: error: {err}\n")
    except OSError as err:  # an output that cannot be written (--plot, --export, export OUT)
        where = f"{err.filename}: " if err.filename else ""
        parser.exit(2, f"surrogate {args.command}: error: cannot write {where}{err.strerror or err}\n")


if __name__ == "__main__":
    sys.exit(main())

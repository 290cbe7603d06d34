"""`surrogate design`: the surrogate's choice of finger for an object and a force, or its Pareto front."""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

from ._cli_base import _subparser
from .geometry import FinRayDesign
from .queries import MIN_FEASIBLE, POINT_FILES, fitted_object
from .simulate import simulate_grasp

EDGE_OF_COLLAPSE = 0.99  # P(feasible) below which `design` suggests --verify


@dataclass(frozen=True)
class DesignQuery:
    """What `design` was asked, as predict_design takes it."""

    obj: str | dict  # a library name or alias, or {"name", "a1", "a2", "e2"} (mm; a point or mesh file's fit)
    force: float | tuple[float, float]  # N, or a band (lo, hi) N
    constraints: dict  # max_stress (MPa) and margin, those given
    space: dict | None  # {"a": (lo, hi), "h": (lo, hi)} mm, or None for the model's box


def _design(args: argparse.Namespace) -> int:
    query = _parse_query(args)
    if args.pareto:
        return _pareto(args, query.obj, query.force, query.space)
    choice = _choose(args, query)
    if choice is None:
        return 1
    out = _record(args, choice, query.force)
    drawn = None
    if args.plot:
        drawn = _draw(args, choice, query.obj)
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
    _print_choice(args, choice, query.force, out)
    _print_tables(args, choice, drawn)
    return 0


def _parse_query(args: argparse.Namespace) -> DesignQuery:
    """The object, force(s), constraints and design box of the command line; ValueError where it is short."""
    from .select import load_selector_model

    is_file = args.object is not None and Path(args.object).suffix.lower() in POINT_FILES
    if args.grasp_axis is not None and not is_file:
        raise ValueError(
            f"--grasp-axis {args.grasp_axis}: for a point or mesh file as --object ({', '.join(POINT_FILES)})"
        )
    if is_file:  # fitted once here, for the search and for --plot alike
        name, shape = fitted_object(args.object, args.grasp_axis)
        obj = {"name": name, "a1": shape.a1, "a2": shape.a2, "e2": shape.e2}
    elif args.object is not None:
        obj = args.object  # a library name or alias
    elif None not in (args.a1, args.a2):
        obj = {"name": "object", "a1": args.a1, "a2": args.a2, "e2": args.e2}
    else:
        raise ValueError("give --object NAME (see surrogate/library/ycb.csv) or --a1 and --a2 (mm) [--e2]")
    if (args.force is None) == (args.force_band is None):
        raise ValueError("give --force N or --force-band LO HI (N), one of them")
    force = args.force if args.force is not None else tuple(args.force_band)
    constraints = {k: v for k, v in (("max_stress", args.max_stress), ("margin", args.margin)) if v is not None}
    space = None
    if args.a_range or args.h_range:  # a box of the user's own inside the model's, the rest from the model
        box = load_selector_model(args.model)[1].get("input_ranges", {}).get("design", {})
        space = {"a": args.a_range or box.get("a"), "h": args.h_range or box.get("h")}
    return DesignQuery(obj, force, constraints, space)


def _choose(args: argparse.Namespace, query: DesignQuery):
    """predict_design's DesignChoice, its warnings on stderr; None (the reason on stderr) where none holds."""
    from .select import NoFeasibleDesign, predict_design

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            choice = predict_design(
                query.obj,
                query.force,
                model=args.model,
                design_space=query.space,
                constraints=query.constraints or None,
                risk=args.risk,
                min_feasible=args.min_feasible,
                verify=args.verify,
                top_k=args.top_k,
                threads=args.threads,
            )
        except NoFeasibleDesign as err:
            sys.stderr.write(f"surrogate design: {err}\n")
            return None
    for w in caught:
        sys.stderr.write(f"warning: {w.message}\n")
    return choice


def _record(args: argparse.Namespace, choice, force) -> dict:
    """The choice as the JSON output's fields (the FE check's too, with --verify)."""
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
    return out


def _draw(args: argparse.Namespace, choice, obj):
    """Simulate the chosen finger with the FE at the (top) force and save its picture; the GraspResult."""
    from .plotting import plot_grasp
    from .queries import physics, resolve_objects
    from .select import load_selector_model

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
    return drawn


def _print_choice(args: argparse.Namespace, choice, force, out: dict) -> None:
    """The choice in words: what to print, how sure, and what to watch."""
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


def _print_tables(args: argparse.Namespace, choice, drawn) -> None:
    """The alternatives, the FE check (--verify) and the drawn FE grasp (--plot)."""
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
        pick = predict_design(
            obj,
            force,
            model=args.model,
            design_space=space,
            risk=args.risk,
            min_feasible=args.min_feasible,
            threads=args.threads,
        )
        chosen = (pick.a, pick.h)
    except NoFeasibleDesign:
        chosen = None
    if args.plot:
        from .plotting import plot_front

        name = obj if isinstance(obj, str) else obj["name"]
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


def add_design_parser(sub) -> None:
    """The `design` subcommand and its options."""
    design = _subparser(sub, "design", "choose the finger to print for an object and a force (surrogate)")
    design.add_argument(
        "--object",
        help="a library object or alias (surrogate/library/ycb.csv), e.g. chips_can or pringles, or a point/mesh file",
    )
    axis_help = "a mesh's or 3D cloud's axis normal to the grasp plane, its height (0, 1, 2 = x, y, z; default 2)"
    design.add_argument("--grasp-axis", type=int, choices=(0, 1, 2), help=axis_help)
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
    design.add_argument(
        "--min-feasible", type=float, default=MIN_FEASIBLE, help=f"least P(not over-shot) (default {MIN_FEASIBLE:g})"
    )
    design.add_argument("--top-k", type=int, default=5, help="alternatives to list and FE-check (default 5)")
    design.add_argument(
        "--verify", action="store_true", help="FE-check the alternatives and answer with the best that holds"
    )
    design.add_argument("--threads", type=int, default=1, help="torch threads of the search (default 1)")
    design.add_argument("--json", action="store_true", help="print JSON")
    design.add_argument("--plot", metavar="OUT.png", help="simulate the chosen finger with the FE and draw it")
    design.add_argument("--export", metavar="OUT.stl|OUT.dxf", help="write the chosen finger for printing")
    design.set_defaults(run=_design)

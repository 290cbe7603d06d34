"""The beam frame against a plane-stress continuum of the same finger (scikit-fem, P2 triangles).

    python benchmarks/continuum.py [--across 2,3,4] [--forces 1.0,1.5] [--joint-zones 0,0.25,0.5,0.75,1]
                                   [--json PATH]

Prints, for the designs (a, h) = (0.5, 11), (0.8, 10), (1.6, 5) on the default finger:
1. mesh refinement of the linear continuum at 0.005 N (max front-flank deflection per `across`);
2. max deflection frame vs continuum and the RMS flank difference / max deflection, for the classic
   centre-line frame and the default frame, against the finest continuum; then on four more designs
   across the box (2b), which the joint rule was not chosen on;
3. the same for the default frame at several joint_zone values;
4. the nonlinear check at 1 N and 1.5 N on two designs: frame (10 load steps) vs St Venant-Kirchhoff
   continuum, with the Newton residuals of the last load step. The default frame's wide-strip law
   is a 3D effect a plane-stress continuum cannot show, so the default frame is also given without it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time

import numpy as np

from surrogate import TPU95A, FingerGeometry, FinRayDesign
from surrogate.continuum.compare import compare
from surrogate.continuum.linear import finger_linear, flank_heights
from surrogate.continuum.nonlinear import finger_nonlinear

DESIGNS = [(0.5, 11.0), (0.8, 10.0), (1.6, 5.0)]
HELD_OUT = [(0.4, 16.0), (1.0, 7.0), (1.2, 20.0), (0.6, 30.0)]  # not looked at when joint_zone was set
NONLINEAR_DESIGNS = [(0.8, 10.0), (0.5, 11.0)]
FORCE = 0.005


def floats(text: str) -> list[float]:
    return [float(x) for x in text.split(",") if x.strip()]


def frames(g: FingerGeometry, nonlinear: bool) -> dict[str, FingerGeometry]:
    out = {"classic": g.classic(), "default": g}
    if nonlinear and g.strip:
        out["default, strip off"] = dataclasses.replace(g, strip=False)
    return out


def bench_refinement(g: FingerGeometry, across: list[float]) -> dict:
    """Linear continuum per design and mesh: the finest is the reference of the frame comparisons."""
    print(f"1. Mesh refinement, linear continuum at F = {FORCE} N (max |u| over the front flank)")
    print(f"   {'a':>4} {'h':>5} {'across':>6} {'dofs':>7} {'max |u| mm':>11} {'change':>8} {'time s':>7}")
    out = {}
    for a, h in DESIGNS:
        d = FinRayDesign(a, h)
        rows, last = [], None
        for n in across:
            t0 = time.perf_counter()
            r = finger_linear(d, g, TPU95A, force=FORCE, heights=flank_heights(d, g), across=n)
            wall = time.perf_counter() - t0
            top = float(np.max(np.linalg.norm(r.displacement, axis=1)))
            change = abs(top / last - 1) if last else None
            shown = "" if change is None else f"{change:.3%}"
            print(f"   {a:4.2f} {h:5.1f} {n:6.1f} {r.dofs:7d} {top:11.6f} {shown:>8} {wall:7.1f}")
            rows.append({"across": n, "dofs": r.dofs, "max": top, "change": change, "time_s": wall, "result": r})
            last = top
        out[(a, h)] = rows
    return out


def print_comparisons(title: str, rows: list[tuple]) -> None:
    print(title)
    print(f"   {'a':>4} {'h':>5} {'frame':>22} {'frame mm':>10} {'cont. mm':>10} {'max err':>8} {'RMS/max':>8}")
    for a, h, name, c in rows:
        print(
            f"   {a:4.2f} {h:5.1f} {name:>22} {c.frame_max:10.5f} {c.continuum_max:10.5f} {c.max_error:+8.2%} "
            f"{c.rms:8.2%}"
        )


def bench_frames(g: FingerGeometry, refs: dict, zones: list[float]) -> tuple[list, list]:
    rows = []
    for (a, h), runs in refs.items():
        for name, fg in frames(g, nonlinear=False).items():
            rows.append(
                (a, h, name, compare(FinRayDesign(a, h), g, TPU95A, frame_geometry=fg, reference=runs[-1]["result"]))
            )
    finest = refs[DESIGNS[0]][-1]["across"]
    print_comparisons(f"2. Frame vs continuum at F = {FORCE} N (continuum at across = {finest:g})", rows)
    held = []
    for a, h in HELD_OUT:
        d = FinRayDesign(a, h)
        ref = finger_linear(d, g, TPU95A, force=FORCE, heights=flank_heights(d, g), across=finest)
        for name, fg in frames(g, nonlinear=False).items():
            held.append((a, h, name, compare(d, g, TPU95A, frame_geometry=fg, reference=ref)))
    print_comparisons("2b. The same on designs that joint_zone = 0.5 was not chosen on", held)
    rows = rows + held
    zone_rows, skipped = [], []
    if zones:
        for z in zones:
            gz = dataclasses.replace(g, joint_zone=z)
            for (a, h), runs in refs.items():
                try:
                    c = compare(FinRayDesign(a, h), g, TPU95A, frame_geometry=gz, reference=runs[-1]["result"])
                except ValueError as err:  # the frame refuses zones that fill an element
                    skipped.append(f"   a = {a}, h = {h}, joint_zone = {z:g}: no frame ({err})")
                    continue
                zone_rows.append((a, h, f"joint_zone {z:g}", c))
        print_comparisons("3. Default frame vs continuum against joint_zone", zone_rows)
        print("\n".join(skipped))
    return rows, zone_rows


def bench_nonlinear(g: FingerGeometry, forces: list[float], across: float) -> list:
    print(f"4. Nonlinear: frame (10 load steps) vs St Venant-Kirchhoff continuum (across = {across:g})")
    rows, table = [], []
    for a, h in NONLINEAR_DESIGNS:
        d = FinRayDesign(a, h)
        for force in forces:
            t0 = time.perf_counter()
            try:
                ref = finger_nonlinear(d, g, TPU95A, force=force, heights=flank_heights(d, g), across=across)
            except RuntimeError as err:
                print(f"   a = {a}, h = {h}, F = {force} N: continuum failed ({err})")
                continue
            wall = time.perf_counter() - t0
            last = ", ".join(f"{x:.1e}" for x in ref.residuals[-1])
            its = sum(len(s) - 1 for s in ref.residuals)
            print(
                f"   a = {a}, h = {h}, F = {force} N: {ref.dofs} dofs, {len(ref.residuals)} load steps, "
                f"{its} Newton iterations, {wall:.0f} s; last step |R| (N): {last}"
            )
            for name, fg in frames(g, nonlinear=True).items():
                try:
                    c = compare(d, g, TPU95A, frame_geometry=fg, reference=ref, steps=10)
                except RuntimeError as err:
                    print(f"   {name}: frame failed ({err})")
                    continue
                rows.append((a, h, f"{name} @ {force:g} N", c))
                table.append(
                    {
                        "a": a,
                        "h": h,
                        "force": force,
                        "frame": name,
                        "dofs": ref.dofs,
                        "time_s": wall,
                        "newton_last_step": list(ref.residuals[-1]),
                        **_figures(c),
                    }
                )
    print_comparisons("", rows)
    return table


def _figures(c) -> dict:
    return {
        "frame_max": c.frame_max,
        "continuum_max": c.continuum_max,
        "max_error": c.max_error,
        "rms": c.rms,
        "y_load": c.y_load,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--across",
        type=floats,
        default=[2.0, 3.0, 4.0],
        help="mesh refinements, elements across a member (default 2,3,4)",
    )
    parser.add_argument(
        "--forces", type=floats, default=[1.0, 1.5], help="nonlinear forces, N (default 1,1.5; empty to skip)"
    )
    parser.add_argument(
        "--nl-across", type=float, default=3.0, help="elements across a member in the nonlinear continuum (default 3)"
    )
    parser.add_argument(
        "--joint-zones",
        type=floats,
        default=[0.0, 0.25, 0.5, 0.75, 1.0],
        help="joint_zone values (default 0,0.25,0.5,0.75,1)",
    )
    parser.add_argument("--json", default="reports/benchmarks/continuum.json", help="where to write the figures")
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} cores; one process")
    g = FingerGeometry()
    t0 = time.perf_counter()
    refs = bench_refinement(g, args.across)
    rows, zone_rows = bench_frames(g, refs, args.joint_zones)
    nonlinear = bench_nonlinear(g, args.forces, args.nl_across) if args.forces else []
    print(f"total {time.perf_counter() - t0:.0f} s")
    if args.json:
        out = {
            "force": FORCE,
            "held_out": [list(d) for d in HELD_OUT],
            "refinement": [
                {"a": a, "h": h, **{k: v for k, v in r.items() if k != "result"}}
                for (a, h), rs in refs.items()
                for r in rs
            ],
            "linear": [{"a": a, "h": h, "frame": name, **_figures(c)} for a, h, name, c in rows + zone_rows],
            "nonlinear": nonlinear,
        }
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)
        print(f"figures written to {args.json}")


if __name__ == "__main__":
    main()

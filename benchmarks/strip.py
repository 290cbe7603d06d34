"""The wide-strip law (surrogate.fe.strip) against a 3D nonlinear continuum of the strip.

    python benchmarks/strip.py [--thickness 1.5 0.8] [--radii 200 100 50 30 15] [--rigid] [--json PATH]

Figures go to reports/benchmarks/strip.json unless --json says otherwise.

For a TPU strip b = 20 mm deep (E = 26 MPa, nu = 0.48), each thickness is bent through the radii
by surrogate.continuum.strip.bend_strip (quarter model, St Venant-Kirchhoff, 27-node hexahedra,
end faces turned on frictionless planes) and the table compares M / (E I kappa) of the solid
with the law's f at the same kappa and with the reference table of the issue (a 3D hexahedral
continuum computed elsewhere). Evidence printed below the table, each a change in %:

- length: the table's strip (L/2 = --half-length) against one of L/2 = --short, same mesh density;
- mesh: the short strip with the element size along x halved and more elements across the depth
  (--ny-fine) and through the thickness (--nz-fine), all at once, against the short strip;
- neo-Hookean: the short strip with a compressible neo-Hookean law instead of SVK (the two agree
  to first order in strain; what they differ by is the material law's share of the answer);
- rigid (--rigid): a strip of L/2 = --rigid-length whose end faces are turned rigidly (they cannot
  curl), read in its middle half, for R >= --rigid-min-radius (its ends turn by L/2R); both it and
  the table are divided by the law at their own kappa, since the stiff end zones leave the middle
  at a slightly larger curvature than L/2R.

A nu = 0 control (no anticlastic coupling; M = E I kappa up to the bending nonlinearity of SVK)
is printed last. Single-threaded BLAS: the kernels are small batched products, and threads only
compete on a shared machine. On two shared cores the default run takes some 6 min, --rigid 10.
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from surrogate.continuum.strip import StripResult, bend_strip
from surrogate.fe.strip import strip_factor

DEPTH, E, NU = 20.0, 26.0, 0.48
# the reference: a 3D nonlinear hexahedral continuum of the strip, mesh change < 0.5 %
REFERENCE = {
    1.5: {200.0: 1.013, 100.0: 1.044, 50.0: 1.115, 30.0: 1.169, 15.0: 1.202},
    0.8: {200.0: 1.041, 100.0: 1.110, 50.0: 1.184, 30.0: 1.211, 15.0: 1.232},
}
REQUIRED = (200.0, 100.0, 50.0, 30.0)  # the law must be within 2 % of the solid at these radii


def solve(
    t: float, radii: list[float], half_length: float, hx: float, ny: int, nz: int, **kw
) -> tuple[StripResult, float]:
    """One load path and its wall time, s."""
    start = time.perf_counter()
    nx = max(1, round(half_length / hx))
    res = bend_strip(DEPTH, t, radii, E, kw.pop("nu", NU), half_length=half_length, nx=nx, ny=ny, nz=nz, **kw)
    return res, time.perf_counter() - start


def summary(res: StripResult, seconds: float, t: float) -> dict:
    """The figures of one load path, as plain lists (one entry per radius)."""
    kappa = np.array([s.kappa for s in res.states])
    EI = E * DEPTH * t**3 / 12
    return {
        "dofs": res.dofs,
        "elements": res.elements,
        "seconds": round(seconds, 1),
        "ratio": [s.ratio for s in res.states],
        "law": strip_factor(DEPTH**2 * kappa / t, NU)[0].tolist(),  # at the curvature the middle took
        "ratio_centre_line": [s.moment / (EI * s.kappa_centre) for s in res.states],
        "kappa": kappa.tolist(),
        "kappa_nominal": [s.kappa_nominal for s in res.states],
        "net_force_t_over_M": [float(np.abs(np.r_[s.force, s.force_mid]).max() * t / s.moment) for s in res.states],
        "moment_mid_over_end": [s.moment_mid / s.moment for s in res.states],
        "newton": [s.newton for s in res.states],
    }


def pct(a: float, b: float) -> str:
    """a against b, in %, signed."""
    return f"{100 * (a / b - 1):+7.3f}"


def run(a: argparse.Namespace, radii: list[float]) -> dict:
    """Every load path the report needs, summarised by thickness and kind."""
    out: dict = {}
    for t in a.thickness:
        jobs = {
            "table": dict(half_length=a.half_length, hx=a.hx, ny=a.ny, nz=a.nz),
            "short": dict(half_length=a.short, hx=a.hx, ny=a.ny, nz=a.nz),
            "fine": dict(half_length=a.short, hx=a.hx / 2, ny=a.ny_fine, nz=a.nz_fine),
            "neo-hookean": dict(half_length=a.short, hx=a.hx, ny=a.ny, nz=a.nz, law="neo-hookean"),
            "nu=0": dict(half_length=a.short, hx=a.hx, ny=4, nz=a.nz, nu=0.0),
        }
        if a.rigid:
            jobs["rigid"] = dict(half_length=a.rigid_length, hx=a.rigid_hx, ny=a.ny, nz=a.nz, end="rigid")
        out[str(t)] = {}
        for kind, kw in jobs.items():
            logging.info("t = %g mm, %s: %s", t, kind, kw)
            path = [R for R in radii if R >= a.rigid_min_radius] if kind == "rigid" else radii
            out[str(t)][kind] = summary(*solve(t, path, **kw), t)
    return out


def report(a: argparse.Namespace, radii: list[float], runs: dict) -> None:
    mesh = f"hx = {a.hx:g} mm along x, {a.ny} x {a.nz} across the half depth x thickness (graded to the edge)"
    print(f"Strip b = {DEPTH:g} mm, E = {E:g} MPa, nu = {NU}: M / (E I kappa), E I = E b t^3 / 12")
    print(f"3D: SVK solid, 27-node hexahedra, quarter of a strip L = {2 * a.half_length:g} mm, {mesh};")
    print("kappa = rotation rate of the sections in the middle; law = surrogate.fe.strip.strip_factor there")
    print()
    print("   t      R    beta |   3D      law  reference | law-3D %  ref-3D % | 3D, centre-line kappa")
    worst = 0.0
    for t in a.thickness:
        r = runs[str(t)]["table"]
        for i, R in enumerate(radii):
            solid, f = r["ratio"][i], r["law"][i]
            ref = REFERENCE.get(t, {}).get(R)
            beta = DEPTH**2 * r["kappa"][i] / t
            refs, dref = (f"{ref:9.3f}", pct(ref, solid)) if ref else ("      n/a", "    n/a")
            print(
                f"{t:4.2f} {R:6.1f} {beta:7.2f} | {solid:.4f}  {f:.4f}  {refs}  | {pct(f, solid)}  {dref}  | "
                f"{r['ratio_centre_line'][i]:.4f}"
            )
            if R in REQUIRED:
                worst = max(worst, abs(f / solid - 1))
    print(
        f"largest |law - 3D| at R = {', '.join(f'{R:g}' for R in REQUIRED)} mm: {100 * worst:.2f} % (required: under "
        "2 %)"
    )
    print()
    print("Evidence, changes in %:")
    print(
        f"  length: L/2 = {a.half_length:g} mm vs {a.short:g} mm, same mesh;  mesh: (hx = {a.hx / 2:g} mm, "
        f"{a.ny_fine} x {a.nz_fine}) vs (hx = {a.hx:g} mm, {a.ny} x {a.nz}), on L/2 = {a.short:g} mm"
    )
    print(
        f"  neo-Hookean vs SVK, on L/2 = {a.short:g} mm"
        + (
            f";  rigid: rigid end faces, L/2 = {a.rigid_length:g} mm, hx = {a.rigid_hx:g} mm, vs the table (each / "
            "law at its kappa)"
            if a.rigid
            else ""
        )
    )
    print(
        "  checks on the table's strip: largest net force (x, z at the end; x at mid-length) times t / M, |M_mid / "
        "M_end - 1|"
    )
    print(
        "   t      R |  length     mesh  neo-Hookean"
        + ("    rigid  kappa_rigid/kappa" if a.rigid else "")
        + " | net force  M_mid/M-1  Newton"
    )
    for t in a.thickness:
        r = runs[str(t)]
        for i, R in enumerate(radii):
            short = r["short"]["ratio"][i]
            changes = [pct(r[kind]["ratio"][i], short) for kind in ("table", "fine", "neo-hookean")]
            line = f"{t:4.2f} {R:6.1f} | {changes[0]}  {changes[1]}  {changes[2]}    "
            if a.rigid and i < len(r["rigid"]["ratio"]):
                rr, tt = r["rigid"], r["table"]
                rigid = pct(rr["ratio"][i] / rr["law"][i], tt["ratio"][i] / tt["law"][i])
                line += f"{rigid}  {rr['kappa'][i] / tt['kappa'][i]:17.4f}"
            elif a.rigid:
                line += "    n/a                n/a"
            tt = r["table"]
            mid = abs(tt["moment_mid_over_end"][i] - 1)
            line += f" | {tt['net_force_t_over_M'][i]:9.1e}  {mid:9.1e}  {tt['newton'][i]:6d}"
            print(line)
    print()
    print("nu = 0 control (no anticlastic coupling), M / (E I kappa) - 1, and that over (kappa t)^2:")
    for t in a.thickness:
        r = runs[str(t)]["nu=0"]
        cells = [
            f"R = {R:g}: {x - 1:+.2e} ({(x - 1) / (k * t) ** 2:+.2f})" for R, x, k in zip(radii, r["ratio"], r["kappa"])
        ]
        print(f"  t = {t:g}: " + ", ".join(cells))
    print()
    print("runs (dofs after constraints, hexahedra in the quarter, wall s):")
    total = 0.0
    for t in a.thickness:
        for kind, v in runs[str(t)].items():
            total += v["seconds"]
            print(f"  t = {t:g} {kind:12s}: {v['dofs']:6d} dofs, {v['elements']:5d} hexahedra, {v['seconds']:7.1f} s")
    print(f"  total {total:.0f} s")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--thickness", type=float, nargs="+", default=[1.5, 0.8], help="t, mm")
    p.add_argument("--radii", type=float, nargs="+", default=[200.0, 100.0, 50.0, 30.0, 15.0], help="R, mm")
    p.add_argument("--half-length", type=float, default=40.0, help="L/2 of the table's strip, mm")
    p.add_argument("--short", type=float, default=5.0, help="L/2 of the strip for the length, mesh and law checks, mm")
    p.add_argument("--hx", type=float, default=1.0, help="element size along the length, mm")
    p.add_argument("--ny", type=int, default=10, help="elements across the half depth (graded to the edge)")
    p.add_argument("--nz", type=int, default=2, help="elements through the thickness")
    p.add_argument("--ny-fine", type=int, default=16)
    p.add_argument("--nz-fine", type=int, default=3)
    p.add_argument("--rigid", action="store_true", help="also a strip with rigidly turned end faces")
    p.add_argument("--rigid-length", type=float, default=80.0, help="its L/2, mm")
    p.add_argument("--rigid-hx", type=float, default=2.0, help="its element size along the length, mm")
    p.add_argument("--rigid-min-radius", type=float, default=30.0, help="its smallest R, mm (its ends turn by L/2R)")
    p.add_argument("--json", default="reports/benchmarks/strip.json", help="write every figure to this path")
    p.add_argument("-v", "--verbose", action="store_true", help="log the runs and load steps")
    a = p.parse_args()
    logging.basicConfig(level=logging.INFO if a.verbose else logging.WARNING, format="%(asctime)s %(message)s")
    logging.getLogger("skfem").setLevel(logging.WARNING)
    radii = sorted(a.radii, reverse=True)
    with threadpool_limits(1):
        runs = run(a, radii)
    report(a, radii, runs)
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        with open(a.json, "w") as fh:
            figures = {"depth": DEPTH, "E": E, "nu": NU, "radii": radii, "args": vars(a), "runs": runs}
            json.dump({**figures, "reference": REFERENCE}, fh, indent=1)


if __name__ == "__main__":
    main()

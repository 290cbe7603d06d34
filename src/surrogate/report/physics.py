"""docs/physics.md: the frame model and its validation, drawn from the physics benchmarks' JSON.

Every table of the page comes from a JSON that a benchmark wrote to reports/benchmarks/ (each names
the command that makes it); a benchmark not run yet leaves a line saying which command to run.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ._continuum import continuum as _continuum
from ._tables import METRICS, drawn_sections, section
from ._tables import pct as _pct
from ._tables import table as _table

__all__ = ["physics_page", "SOURCES"]

SOURCES = {
    "continuum": "python benchmarks/continuum.py",
    "strip": "python benchmarks/strip.py --rigid",
    "frame_models": "python benchmarks/frame_models.py",
    "design_box": "python benchmarks/design_box.py",
    "design_choices": "python benchmarks/design_choices.py",
    "metrics_by_box": "python benchmarks/metrics_by_box.py",
    "fold_search": "python benchmarks/fold_search.py",
    "fe": "python benchmarks/fe.py",
}


def _strip(data: dict) -> str:
    reference = data.get("reference", {})
    rows = []
    for t, run in data["runs"].items():
        table = run["table"]
        for i, R in enumerate(data["radii"]):
            solid, law = table["ratio"][i], table["law"][i]
            ref = reference.get(t, {}).get(str(float(R)))
            rows.append(
                [
                    f"{float(t):g}",
                    f"{R:g}",
                    f"{solid:.4f}",
                    f"{law:.4f}",
                    _pct(law / solid - 1, True),
                    "" if ref is None else f"{ref:.3f}",
                ]
            )
    return "\n".join(
        [
            f"M / (E I kappa) of a strip b = {data['depth']:g} mm deep bent to radius R (E = {data['E']:g} MPa, nu = "
            f"{data['nu']}): "
            "our 3D continuum (quarter model, 27-node hexahedra, St Venant-Kirchhoff), the beam's law, and the "
            "issue's reference:",
            "",
            _table(["t mm", "R mm", "3D continuum", "beam law", "law - 3D", "reference"], rows),
        ]
    )


def _frame_models(data: dict) -> str:
    rows = [
        [
            r["model"],
            f"{r['travel_ratio']:.3f}",
            f"{r['capacity_ratio']:.3f} ({r['capacity_cases']})",
            _pct(r["status_changed"]),
            _pct(r["failed"]),
        ]
        for r in data["cases"]
    ]
    optima: dict[tuple, dict] = {}
    for r in data["optima"]:
        optima.setdefault((r["object"], r["F"]), {})[r["frame"]] = r
    opt_rows = [
        [f"{name} at {F:g} N"]
        + [f"a = {v['a']:.2f}, h = {v['h']:.1f} (w_G {v['quality']:.3f})" for v in (d["classic"], d["default"])]
        for (name, F), d in optima.items()
    ]
    return "\n".join(
        [
            f"{data['n']} Sobol cases over the dataset's box (seed {data['seed']}), each refinement alone and all "
            "three, "
            "as medians of the ratio to the classic frame (base travel where both grasps hold; capacity where both "
            "measured it):",
            "",
            _table(["frame", "base travel", "capacity (cases)", "status changed", "failed"], rows),
            "",
            "The FE optimum of the paper's three cases on a grid over the design box:",
            "",
            _table(["case", "classic frame", "refined frame (default)"], opt_rows),
        ]
    )


def _design_box(data: dict) -> str:
    rows = [
        [
            r["object"],
            f"{r['F']:g}",
            f"{r['a']:.2f}",
            f"{r['h']:.1f}",
            f"{r['quality']:.3f}",
            "" if r["best_h_le_16"] is None else f"{r['best_h_le_16']:.3f}",
            ", ".join(r["bounds"]),
        ]
        for r in data["rows"]
    ]
    box = data["box"]
    counts = ", ".join(f"{k} {v}" for k, v in data["counts"].items())
    return "\n".join(
        [
            f"FE optimum of every library object at 1, 2 and 3 N on a {data['grid'][0]} x {data['grid'][1]} grid "
            f"over a in {box['a']}, "
            f"h in {box['h']} mm, with the best quality that h <= 16 mm (the box before) allowed:",
            "",
            _table(["object", "F N", "a mm", "h mm", "w_G", "best w_G, h <= 16", "on the bound"], rows),
            "",
            f"Counts: {counts}.",
        ]
    )


def _design_choices(data: dict) -> str:
    rows = [
        [r["object"], f"{r['F']:g}", "no answer", "", "", "", "", ""]
        if "no_answer" in r
        else [
            r["object"],
            f"{r['F']:g}",
            f"{r['a']:.2f}",
            f"{r['h']:.2f}",
            f"{r['quality']:.3f}",
            f"{r['feasible_prob']:.3f}",
            "yes" if r["in_distribution"] else "no",
            ", ".join(r["bounds"]),
        ]
        for r in data["rows"]
    ]
    refusals = [f"{r['object']} at {r['F']:g} N: {r['no_answer']}" for r in data["rows"] if "no_answer" in r]
    counts = ", ".join(f"{k} {v}" for k, v in data["counts"].items())
    return "\n".join(
        [
            f"`predict_design` with `{data['model']}` for every library object at 1, 2 and 3 N (box a in "
            f"{data['box']['a']}, "
            f'h in {data["box"]["h"]} mm; "in range": the object inside the training ranges):',
            "",
            _table(["object", "F N", "a mm", "h mm", "w_G", "P(feasible)", "in range", "on the bound"], rows),
            "",
            f"Counts: {counts}.",
            *(
                ["", "Where `predict_design` gave no answer, it said:", ""] + [f"- {r}" for r in refusals]
                if refusals
                else []
            ),
        ]
    )


def _fe(data: dict) -> str:
    rows = [
        [
            name,
            f"{m['median_ms']:.1f}",
            f"{m['mean_ms']:.1f}",
            f"{m['evaluations_median']:.0f}",
            _pct(m["ok"]),
            _pct(m["overshot"]),
            _pct(m["failed"]),
        ]
        for name, m in data["models"].items()
    ]
    return "\n".join(
        [
            f"simulate_grasp over {data['n']} Sobol cases (seed {data['seed']}), the two frames alternating on one "
            "core:",
            "",
            _table(["frame", "median ms", "mean ms", "Newton evaluations", "ok", "over-shot", "failed"], rows),
            "",
            f"Median time, refined / classic: {data['median_ratio']:.2f}. solve_frame on a 50-element cantilever: "
            f"{data['cantilever_median_ms']:.2f} ms.",
        ]
    )


def _fold_search(data: dict) -> str:
    return (
        f"Of {data['cases']} Sobol cases of the dataset's box (seed {data['seed']}), traced as the generator traces "
        f"them, {data['limit_points']} meet a limit point below their highest force; from the last state before it, "
        f"the closing curve F(delta) marched with the closing held in {data['step_mm']:g} mm steps over the top "
        f"({data['marched']} marched). The capacity against the curve's top: median |error| "
        f"{data['median_abs_error']:.1e}, largest {_pct(data['largest_error'], True)}; "
        f"{data['beyond_resolution']} beyond the trace's resolution of 0.2% ({data['below']} of them below the top)."
    )


def _metrics_by_box(data: dict) -> str:
    # w_G MAE to five decimals here: the issue's bar on the old box is 0.0017.
    keys = METRICS | {"quality_mae": (METRICS["quality_mae"][0], lambda v: f"{v:.5f}")}
    parts = data["parts"]
    shown = [k for k in keys if any(k in p for p in parts.values())]
    rows = [[keys[k][0]] + [keys[k][1](p[k]) if k in p else "" for p in parts.values()] for k in shown]
    return "\n".join(
        [
            f"The `{data['experiment']}` surrogate's test rows (held-out objects) on either side of "
            f"h = {data['h']:g} mm, the top of the box before it grew:",
            "",
            _table(["metric", *parts], rows),
        ]
    )


SECTIONS: list[tuple[str, str, Callable[[dict], str]]] = [
    ("continuum", "The frame against a plane-stress continuum of the finger", _continuum),
    ("strip", "The wide-strip law against a 3D continuum of a strip", _strip),
    ("frame_models", "What the refined frame changes", _frame_models),
    ("design_box", "The design box", _design_box),
    ("design_choices", "Where the surrogate's choices fall", _design_choices),
    ("metrics_by_box", "The surrogate inside and outside the old box", _metrics_by_box),
    ("fold_search", "The capacity against the closing curve", _fold_search),
    ("fe", "Speed", _fe),
]

INTRO = """# The physics and its validation

The finger is a plane frame of co-rotational beams (exact for large rotations as the mesh refines).
Three refinements over a centre-line Euler-Bernoulli frame are on in the frames that `build_frame`
makes (`FingerGeometry.joints`, `shear`, `strip`; `FingerGeometry().classic()` turns them off, and a
`Frame` built by hand is classic unless it asks for them):

- **Rigid joint zones.** Where a rib meets a flank the members overlap, and the material there is
  nearly rigid where a centre-line frame counts it as flexible. Each member gets a rigid end zone of
  `joint_zone` = 0.5 of the other member's half-width, measured along its axis ((w/2) / sin of the
  angle between them): one rule from the geometry for every design. The zone is rigid in bending
  only: along the member's axis the stress flows through the joint in the member's own section, so
  the joint stretches with it.
- **Timoshenko shear** (shear factor 5/6), exact in linear theory for any element length; it matters
  for stubby flank segments between dense thick ribs.
- **The wide-strip law.** Members are 20 mm deep and 0.4-1.6 mm thick; a wide strip bent hard cannot
  curl sideways (anticlastic curvature), so it stiffens from E I towards E I / (1 - nu^2) (1.30 at
  nu = 0.48). The law is Ashwell's (1950) plate-strip solution, M = E I kappa f(beta) with
  beta = b^2 kappa / t, on each element's mean curvature with its exact tangent
  (`surrogate.fe.strip`), for members at least 4 thicknesses deep.

Each table below comes from a benchmark's JSON in `reports/benchmarks/`; the command that makes
it is named with it, and `python -m surrogate.report` rewrites this page from them.
"""


def physics_page(reports: Path, earlier: str = "") -> str:
    """The page's Markdown from the JSON figures in `reports` (reports/benchmarks); a section whose
    JSON is missing is kept from `earlier`, the page as last drawn (see `section`)."""
    parts, drawn = [INTRO], drawn_sections(earlier)
    for key, title, render in SECTIONS:
        parts.append(section(title, SOURCES[key], reports / f"{key}.json", render, drawn))
    return "\n".join(parts)

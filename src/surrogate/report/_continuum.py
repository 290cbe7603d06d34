"""The continuum section of docs/physics.md: the frame against the plane-stress continuum of the finger."""

from __future__ import annotations

from ._tables import pct as _pct
from ._tables import table as _table

__all__ = ["continuum"]


def _continuum_rows(data: dict) -> list[list[str]]:
    held_out = {tuple(d) for d in data.get("held_out", [])}
    rows = [
        [
            f"a = {r['a']:g}, h = {r['h']:g}" + (" (held out)" if (r["a"], r["h"]) in held_out else ""),
            r["frame"],
            f"{r['frame_max']:.5f}",
            f"{r['continuum_max']:.5f}",
            _pct(r["max_error"], True),
            _pct(r["rms"]),
        ]
        for r in data["linear"]
        if r["frame"] in ("classic", "default")
    ]
    return sorted(rows, key=lambda row: (row[1] != "classic", row[0]))  # classic first, each by design


def _joint_zone_rows(data: dict) -> list[list[str]]:
    return [
        [f"a = {r['a']:g}, h = {r['h']:g}", r["frame"].split()[-1], _pct(r["max_error"], True), _pct(r["rms"])]
        for r in data["linear"]
        if r["frame"].startswith("joint_zone")
    ]


def _refinement_rows(data: dict) -> list[list[str]]:
    return [
        [
            f"a = {r['a']:g}, h = {r['h']:g}",
            f"{r['across']:g}",
            r["dofs"],
            f"{r['max']:.6f}",
            "" if r["change"] is None else _pct(r["change"]),
        ]
        for r in data["refinement"]
    ]


def _nonlinear_rows(data: dict) -> list[list[str]]:
    return [
        [
            f"a = {r['a']:g}, h = {r['h']:g}",
            f"{r['force']:g}",
            r["frame"],
            f"{r['frame_max']:.3f}",
            f"{r['continuum_max']:.3f}",
            _pct(r["max_error"], True),
            _pct(r["rms"]),
        ]
        for r in data.get("nonlinear", [])
    ]


def continuum(data: dict) -> str:
    """The section's Markdown from benchmarks/continuum.py's JSON."""
    out = [
        f"Linear, {data['force']} N at the front flank (0.55 L), front-flank deflection of the frame against the "
        "plane-stress continuum (max |u| and the RMS difference over the front-flank nodes / the continuum's max; "
        "joint_zone = 0.5 was not chosen on the designs marked held out):",
        "",
        _table(
            ["design", "frame", "frame max mm", "continuum max mm", "max deflection", "RMS / max"],
            _continuum_rows(data),
        ),
        "",
        "Mesh refinement of the continuum (elements across every member):",
        "",
        _table(["design", "across", "dofs", "max mm", "change"], _refinement_rows(data)),
    ]
    zones = _joint_zone_rows(data)
    if zones:
        out += [
            "",
            "The default frame against the joint zone's fraction of the adjoining half-width:",
            "",
            _table(["design", "joint_zone", "max deflection", "RMS / max"], zones),
        ]
    nonlinear = _nonlinear_rows(data)
    if nonlinear:
        out += [
            "",
            "Large deflection, a dead load at the same point, against the St Venant-Kirchhoff continuum (plane "
            "stress, so "
            "without the wide-strip effect; the default frame is shown without its strip law too):",
            "",
            _table(
                ["design", "F N", "frame", "frame max mm", "continuum max mm", "max deflection", "RMS / max"], nonlinear
            ),
        ]
    return "\n".join(out)

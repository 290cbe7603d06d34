"""Markdown pieces shared by the generated pages: tables, percentages, a section with its command."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["table", "pct", "ms", "section", "read", "METRICS"]


def table(header: list[str], rows: list[list[Any]]) -> str:
    """A Markdown table: one header row, then one row per list (cells formatted with str)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def pct(x: float, signed: bool = False) -> str:
    """A fraction as a percentage with two decimals (a sign when `signed`)."""
    return f"{100 * x:+.2f}%" if signed else f"{100 * x:.2f}%"


def ms(v: float) -> str:
    """A time in milliseconds with one decimal."""
    return f"{v:.1f} ms"


def read(path: Path) -> dict | None:
    """A benchmark's or report's JSON, or None when it has not been written yet."""
    return json.loads(path.read_text()) if path.exists() else None


def section(title: str, command: str, path: Path, render: Callable[[dict], str]) -> str:
    """A page section: its title, the command that writes `path`, then `render` of the JSON there.

    A JSON not written yet gives a line naming the command that writes it, so a page never shows a
    figure that no file on disk backs.
    """
    head = f"## {title}\n\n`{command}`\n"
    data = read(path)
    body = f"Not run yet: `{command}` writes {path}.\n" if data is None else render(data) + "\n"
    return head + "\n" + body


# The surrogate's test metrics (surrogate.training.metrics keys): label and format, for every page.
METRICS = {
    "flank_rmse_rel": ("flank RMSE / max deflection", pct),
    "flank_rmse_mm": ("flank RMSE, mm", lambda v: f"{v:.3f}"),
    "quality_mae": ("w_G MAE", lambda v: f"{v:.4f}"),
    "feasible_acc": ("feasible accuracy", pct),
    "feasible_brier": ("feasible Brier score", lambda v: f"{v:.4f}"),
    "max_stress_mae_mpa": ("max stress MAE, MPa", lambda v: f"{v:.3f}"),
    "contact_force_mae_n": ("closing force MAE, N", lambda v: f"{v:.3f}"),
    "capacity_rmse_rel": ("capacity RMSE (log)", lambda v: f"{v:.3f}"),
    "n": ("rows", lambda v: f"{v:.0f}"),
}

"""Markdown pieces shared by the generated pages: tables, percentages, a section with its command."""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .._files import trained_run
from ..simulate import FE_REVISION

__all__ = [
    "table",
    "pct",
    "ms",
    "section",
    "read",
    "stale_note",
    "drawn_sections",
    "kept_standing",
    "model_marked",
    "MODEL_KEPT",
    "METRICS",
    "FIT_METRICS",
]

# The files whose figures the press makes (simulate_grasp's loading, or a model trained on its
# rows): each records the FE_REVISION it was measured on, and a page marks one from an earlier
# revision. The continuum and strip checks do not press: a solver revision leaves them standing.
PRESS_FIGURES = frozenset(
    {
        "fe",
        "fold_search",
        "generate",
        "profile_fe",
        "fresh_train",
        "fit_steps",
        "selection_seeds",
        "frame_models",
        "design_box",
        "design_choices",
        "design_selection",
        "metrics_by_box",
        "search_settings",
        "min_feasible",
        "pareto",
        "active_curve",
        "metrics",
        "selection",
    }
)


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


def stale_note(path: Path, data: dict) -> str | None:
    """Why the figures of `path` (its JSON `data`) no longer stand, or None when they do: a press
    figure (PRESS_FIGURES) measured on another FE_REVISION than this code's, or on one unrecorded;
    a training run's metrics whose run had another recipe than this code's config (`_recipe_note`);
    or figures drawn from a model (`data["model_runs"]`: each folder, relative to the working directory,
    and the MLflow run that had trained the model there) that has been trained again since."""
    if path.stem in PRESS_FIGURES and data.get("fe_revision") != FE_REVISION:
        was = "an unrecorded" if data.get("fe_revision") is None else f"revision {data['fe_revision']}, an"
        return f"measured on {was} earlier FE than this code's (revision {FE_REVISION})"
    recipe = _recipe_note(path)
    if recipe is not None:
        return recipe
    runs = data.get("model_runs") or {}
    retrained = [folder for folder, run in runs.items() if trained_run(folder) not in (None, run)]
    if retrained:
        return f"drawn from an earlier training of {', '.join(f'`{f}`' for f in retrained)} than the one there now"
    return None


def _recipe_note(path: Path) -> str | None:
    """For a training run's metrics.json: the settings in which that run (config.yaml beside it)
    differs from this code's config of its experiment (`fit_differences`); None where they agree, or
    where the experiment is not one of the config folder's."""
    ran_file = path.parent / "config.yaml"
    if path.name != "metrics.json" or not ran_file.exists():
        return None
    import yaml

    from ..jobs import compose_config, config_dir
    from ..training_record import fit_differences

    ran = yaml.safe_load(ran_file.read_text()) or {}
    name = ran.get("name")
    if not isinstance(name, str) or not (config_dir() / "experiment" / f"{name}.yaml").exists():
        return None
    differ = fit_differences(ran, compose_config(f"+experiment={name}"))
    if not differ:
        return None
    sections = ", ".join(f"`{s}`" for s in differ)
    return f"trained with other {sections} settings ({ran_file.as_posix()}) than this code's config of `{name}`"


def section(
    title: str, command: str, path: Path, render: Callable[[dict], str], earlier: dict[str, str] | None = None
) -> str:
    """A page section: its title, the command that writes `path`, then `render` of the JSON there.

    The figures carry a hidden line naming their file and its FE revision. A JSON not on disk keeps
    the section of the page's earlier drawing (`earlier`, from `drawn_sections`) under a note that
    says so, and whether its figures still stand; with none to keep, a line names the command that
    writes the file. One from an earlier FE, or from a model trained again since (`stale_note`),
    says so above its figures, and the kept section of one so marked keeps the mark.
    """
    head = f"## {title}\n\n`{command}`\n"
    data = read(path)
    if data is None:
        body = (earlier or {}).get(title, "")
        kept = _figures_of(body)
        if kept:
            note = kept_note(kept, command, path, was_stale=_marked_stale(body))
            # a mark on the model stays: nothing here can tell whether it still holds
            note += "".join(f"\n\n{ln}" for ln in body.splitlines() if model_marked(ln))
            return head + "\n" + note + "\n\n" + kept + "\n"
        return head + "\n" + f"Not run yet: `{command}` writes {path}.\n"
    mark = f"<!-- drawn from {path.as_posix()}, FE revision {data.get('fe_revision', 'unrecorded')} -->"
    note = stale_note(path, data)
    warning = "" if note is None else f"**Stale:** {note}; `{command}` measures them again.\n\n"
    return head + "\n" + mark + "\n" + warning + render(data) + "\n"


# How `stale_note` begins where the model, not the FE, is why, and the README's kept rows say so: a
# mark kept with the figures when their file is gone
MODEL_KEPT = "its model was trained again or with other settings"
MODEL_MARKS = ("drawn from an earlier training", "trained with other", MODEL_KEPT)


def model_marked(text: str) -> bool:
    """Whether a drawn page's line or table cell carries a stale mark on its model (MODEL_MARKS)."""
    return ("**Stale:** " in text or " (stale" in text) and any(m in text for m in MODEL_MARKS)


_MARK = re.compile(r"<!-- drawn from \S+, FE revision (?P<revision>\d+|unrecorded) -->")
_KEPT = "**Kept from the last drawing:**"


def drawn_sections(page: str) -> dict[str, str]:
    """An earlier drawing of a page, by section: each `## title` -> the text under its heading."""
    parts = re.split(r"^## (.+)$", page, flags=re.MULTILINE)
    return {parts[i].strip(): parts[i + 1] for i in range(1, len(parts), 2)}


def _figures_of(body: str) -> str:
    """A drawn section's figures: its text without the command line, the notes above the figures
    (they are recomputed) and a line saying it was not run; "" where nothing is left."""
    lines = body.strip().splitlines()
    if lines and lines[0].startswith("`") and lines[0].endswith("`"):
        lines = lines[1:]
    lines = [ln for ln in lines if not ln.startswith((_KEPT, "**Stale:**", "Not run yet:"))]
    return "\n".join(lines).strip()


def _marked_stale(body: str) -> bool:
    """Whether a drawn section's notes said its figures came from an earlier FE."""
    notes = [ln for ln in body.splitlines() if ln.startswith(("**Stale:**", _KEPT))]
    return any("earlier FE" in ln for ln in notes)


def kept_standing(path: Path, revision: str | None, marked_stale: bool) -> str:
    """Whether figures kept from an earlier drawing of `path` still stand, for the page's notes and
    the README's marks alike: "not pressed" (not a press figure: they stand), "stands" (drawn on
    this FE revision), "stale" (on another, or on an unrecorded one), and where that drawing
    recorded no revision (`revision` None), "marked stale" (it said they were stale) or "unrecorded"."""
    if path.stem not in PRESS_FIGURES:
        return "not pressed"
    if revision is None:
        return "marked stale" if marked_stale else "unrecorded"
    return "stands" if revision == str(FE_REVISION) else "stale"


def kept_note(figures: str, command: str, path: Path, was_stale: bool = False) -> str:
    """The note over figures kept from a page's earlier drawing because `path` is not on disk:
    whether they still stand (`kept_standing`, from the FE revision their hidden line records;
    `was_stale`: that drawing marked them as measured on an earlier FE)."""
    mark = _MARK.search(figures)
    revision = None if mark is None else mark["revision"]
    where = f"{_KEPT} {path} is not on this machine"
    again = f"`{command}` measures them again"
    standing = kept_standing(path, revision, was_stale)
    if standing == "not pressed":
        return f"{where}; its figures do not come from the press, and stand whatever the FE revision."
    if standing == "marked stale":
        return f"{where}; that drawing marked its figures as measured on an earlier FE than its own; {again}."
    if standing == "unrecorded":
        return f"{where}, and that drawing did not record the FE revision of its figures; {again}."
    if standing == "stale":
        was = "an unrecorded" if revision == "unrecorded" else f"revision {revision}, an"
        now = f"this code's (revision {FE_REVISION})"
        return f"{where}; its figures were measured on {was} earlier FE than {now}; {again}."
    return f"{where}; its figures stand (FE revision {revision})."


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
# The four a change of the model or the recipe is judged by (the reference figures)
FIT_METRICS = {k: METRICS[k] for k in ("flank_rmse_rel", "quality_mae", "feasible_acc", "capacity_rmse_rel")}

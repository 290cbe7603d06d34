"""The README's table of headline figures, each with the command that measured it."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

from ._tables import MODEL_KEPT, kept_standing, model_marked, ms, pct, read, stale_note, table
from .results import COMMANDS, EVALUATE, TRAIN, Sources

__all__ = ["headline_table"]


def _active(d: dict) -> list[tuple[str, str]]:
    """The active plan's final model against the Sobol plan's, on the evaluation's queries."""
    act, sob = d["final"]["tpu95a_active"], d["final"]["tpu95a"]
    name = f"active learning, {act['n_cases']} FE cases: regret median / 95th pct (Sobol, {sob['n_cases']})"
    pair = lambda p: f"{pct(p['median_regret'])} / {pct(p['p95_regret'])}"  # noqa: E731
    return [(name, f"{pair(act)} ({pair(sob)})")]


def _drawn_rows(table_text: str) -> list[list[str]]:
    """The rows of an earlier drawing of the table: [figure, value, measured by] each."""
    cells = [[c.strip() for c in line.strip().strip("|").split("|")] for line in table_text.splitlines()]
    return [c for c in cells[2:] if len(c) == 3]


_REVISION = re.compile(r" ?<!-- FE revision (\d+|unrecorded) -->")
_OLD_MARK = re.compile(r" \((?:stale|kept)\b")  # where an earlier drawing's mark on a figure begins


def _kept_value(cell: str, path: Path) -> str:
    """A value of the earlier table, kept because `path` is not on disk: its figure, and a mark
    saying so and whether it stands (`kept_standing`, from the FE revision the cell records)."""
    found = _REVISION.search(cell)
    revision = None if found is None else found[1]
    figure = _OLD_MARK.split(_REVISION.sub("", cell))[0]
    hidden = "" if revision is None else f" <!-- FE revision {revision} -->"
    if model_marked(cell):  # nothing here tells whether the model still differs
        return f"{figure} (stale, kept: {MODEL_KEPT}, {path} is not here){hidden}"
    standing = kept_standing(path, revision, marked_stale=" (stale" in cell)
    if standing == "marked stale":
        return f"{figure} (stale, kept: {path} is not here; that drawing marked it stale)"
    if standing == "unrecorded":
        return f"{figure} (kept: {path} is not here, and its FE revision was not recorded)"
    if standing == "stale":
        return f"{figure} (stale, kept: measured on FE revision {revision}, {path} is not here){hidden}"
    return f"{figure} (kept: {path} is not here){hidden}"


def _rows_of(
    path: Path, command: str, figures: Callable[[dict], list[tuple[str, str]]], drawn: list[list[str]]
) -> list[list[str]]:
    """The table's rows for the figures of `path`: drawn from it, or where it is not on disk, the
    rows of the earlier drawing (`drawn`) that `command` measured, marked as kept."""
    data = read(path)
    if data is None:
        kept = [[name, _kept_value(value, path), by] for name, value, by in drawn if by == f"`{command}`" and value]
        return kept or [[f"(not run yet: `{command}`)", "", ""]]
    note = stale_note(path, data)
    mark = "" if note is None else f" (stale: {note})"
    mark += f" <!-- FE revision {data.get('fe_revision', 'unrecorded')} -->"  # read when the row is kept
    return [[name, value + mark, f"`{command}`"] for name, value in figures(data)]


def _headline_rows(src: Sources, earlier: str) -> list[list[str]]:
    rows: list[list[str]] = []
    drawn = _drawn_rows(earlier)

    def add(path: Path, command: str, figures: Callable[[dict], list[tuple[str, str]]]) -> None:
        rows.extend(_rows_of(path, command, figures, drawn))

    add(
        src.bench("fresh_train"),
        COMMANDS["fresh_train"],
        lambda d: [("`make train` on a fresh clone, 2 cores", f"{d['total_s'] / 60:.1f} min")],
    )
    add(
        src.experiment / "selection.json",
        EVALUATE,
        lambda d: [
            (
                "design regret, median / 95th pct (the paper's lookup)",
                f"{pct(d['summary']['surrogate']['median_regret'])} / {pct(d['summary']['surrogate']['p95_regret'])} "
                f"({pct(d['summary']['lookup']['median_regret'])} / {pct(d['summary']['lookup']['p95_regret'])})",
            ),
        ],
    )
    add(src.bench("active_curve"), COMMANDS["active_curve"], _active)
    add(
        src.bench("design_selection"),
        COMMANDS["design_selection"],
        lambda d: [("`predict_design` latency, idle", ms(d["idle/one_thread"]["median_ms"]))],
    )
    add(
        src.experiment / "metrics.json",
        TRAIN,
        lambda m: [
            ("flank RMSE / max deflection, unseen objects", pct(m["test/flank_rmse_rel"])),
            ("feasibility accuracy, unseen objects", pct(m["test/feasible_acc"])),
        ],
    )
    add(
        src.bench("continuum"),
        COMMANDS["continuum"],
        lambda d: [
            (
                "frame vs plane-stress continuum, worst RMS flank error",
                pct(max(r["rms"] for r in d["linear"] if r["frame"] == "default")),
            ),
        ],
    )
    add(
        src.bench("fe"),
        COMMANDS["fe"],
        lambda d: [("one FE case (one force), median", ms(next(iter(d["models"].values()))["median_ms"]))],
    )
    _factory_rows(src, add)
    return rows


def _factory_rows(src: Sources, add: Callable) -> None:
    """The data factory's rows: where a trace spends its time, and the dataset's rate."""
    add(
        src.bench("profile_fe"),
        COMMANDS["profile_fe"],
        lambda d: [
            (
                "where an FE trace spends its time (own time, top three)",
                ", ".join(f"{t['function'].split(':')[-1]} {pct(t['share'])}" for t in d["top"][:3]),
            )
        ],
    )
    add(
        src.bench("generate"),
        COMMANDS["generate"],
        lambda d: [(f"dataset rows per second, {d['jobs']} workers", f"{d['rows_per_s_n']:.0f}")],
    )
    add(
        src.bench("speedup"),
        COMMANDS["speedup"],
        lambda d: [
            (
                f"against `{d['base'].split()[0]}` (one FE case a row), same run: FE case median, dataset rows/s",
                f"x{d['fe']['head']['median_ms'] / d['fe']['base']['median_ms']:.2f}, "
                f"x{d['generate']['head']['rows_per_s'] / d['generate']['base']['rows_per_s']:.1f}",
            )
        ],
    )


def headline_table(src: Sources, earlier: str = "") -> str:
    """The README's table of headline figures, each with the command that measured it; the rows of
    a file that is missing are kept from `earlier`, the table as last drawn, and marked so."""
    return table(["figure", "value", "measured by"], _headline_rows(src, earlier))

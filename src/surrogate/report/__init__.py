"""The generated pages: `python -m surrogate.report` (or `make docs`) redraws docs/physics.md,
docs/results.md and the README's headline table from reports/ and the benchmarks' JSON.

No figure on those pages is typed by hand: each comes from a file that the command named beside it
wrote. Where that file is not on disk, the page's earlier drawing of those figures stays, under a
note saying so and whether they still stand (a checkout has only the benchmarks run on it); where
there is none, a line says which command writes the file.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from .._files import atomic_write_text
from .headline import headline_table
from .physics import physics_page
from .results import Sources, results_page

__all__ = ["physics_page", "results_page", "headline_table", "Sources", "with_headline", "main"]

BEGIN = "<!-- headline: drawn by `make docs` from reports/; do not edit by hand -->"
END = "<!-- /headline -->"


def with_headline(readme: str, headline: str) -> str:
    """`readme` with the text between its headline markers replaced by `headline`.

    Raises:
        ValueError: the README lacks the pair of markers (the table would have nowhere to go).
    """
    pattern = re.compile(re.escape(BEGIN) + r".*?" + re.escape(END), re.DOTALL)
    if not pattern.search(readme):
        raise ValueError(f"the README has no headline markers: put {BEGIN!r} and {END!r} where the table goes")
    return pattern.sub(lambda _: f"{BEGIN}\n{headline}\n{END}", readme, count=1)


def drawn_headline(readme: str) -> str:
    """The headline table as the README holds it now ("" without the markers)."""
    found = re.search(re.escape(BEGIN) + r"(.*?)" + re.escape(END), readme, re.DOTALL)
    return found[1] if found else ""


def _text(path: Path) -> str:
    return path.read_text() if path.exists() else ""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m surrogate.report", description=__doc__.splitlines()[0])
    parser.add_argument("--reports", default="reports/benchmarks", help="folder of the benchmarks' JSON figures")
    parser.add_argument("--experiment", default="reports/tpu95a", help="the experiment's reports folder")
    parser.add_argument("--dataset", default="data/fe/tpu95a", help="the experiment's dataset folder")
    parser.add_argument("--docs", default="docs", help="where physics.md and results.md go")
    parser.add_argument("--readme", default="README.md", help="the README whose headline table is redrawn")
    args = parser.parse_args(argv)
    src = Sources(Path(args.reports), Path(args.experiment), Path(args.dataset))
    docs, readme = Path(args.docs), Path(args.readme)
    docs.mkdir(parents=True, exist_ok=True)
    drawn = {name: _text(docs / name) for name in ("physics.md", "results.md")}
    pages = {
        docs / "physics.md": physics_page(src.benchmarks, drawn["physics.md"]),
        docs / "results.md": results_page(src, drawn["results.md"]),
    }
    if readme.exists():
        text = readme.read_text()
        pages[readme] = with_headline(text, headline_table(src, drawn_headline(text)))
    for path, text in pages.items():
        atomic_write_text(path, text)
        print(f"wrote {path}")
    return 0

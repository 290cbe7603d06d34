"""The README and docs/ say only what is true: short, links that resolve, commands that exist, examples that hold."""

import re
from pathlib import Path

import pytest

from surrogate import FinRayDesign, Superquadric, simulate_forces, simulate_grasp
from surrogate.report import BEGIN, END

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_the_readme_is_at_most_8_kb_and_carries_the_generated_table():
    text = (ROOT / "README.md").read_text()
    assert len(text.encode()) <= 8192
    assert BEGIN in text and END in text


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_links_files_make_targets_and_benchmarks_exist(page):
    text = page.read_text()
    for target in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", text):  # relative Markdown links
        assert (page.parent / target).exists(), f"{page.name} links to {target}, which does not exist"
    makefile = (ROOT / "Makefile").read_text()
    for target in set(re.findall(r"`make ([a-z-]+)", text)):
        assert re.search(rf"^{target}:", makefile, re.M), f"{page.name} names `make {target}`, not in the Makefile"
    for script in set(re.findall(r"(benchmarks/[a-z_]+\.py|tests/test_[a-z_0-9]+\.py|notebooks/\S+\.ipynb)", text)):
        assert (ROOT / script).exists(), f"{page.name} names {script}, which does not exist"


def test_the_grasp_examples_print_what_the_pages_say():
    r = simulate_grasp(FinRayDesign(a=0.8, h=10.0), Superquadric(a1=37.5, a2=37.5, e2=1.0), force=3.0)
    assert (r.status, round(r.quality, 3), round(r.max_stress, 2), r.flank.shape) == ("ok", 0.739, 3.07, (64, 2))
    rows = simulate_forces(FinRayDesign(a=0.8, h=10.0), Superquadric(37.5, 37.5, 1.0), [1.0, 2.5, 4.0], probe_force=7.5)
    assert [(r.status, round(r.quality, 3)) for r in rows] == [("ok", 0.654), ("ok", 0.726), ("ok", 0.757)]
    assert rows[0].capacity_exact and f"{rows[0].capacity:.2f}" == "4.50"
    for page in ("README.md", "docs/getting-started.md"):
        assert "('ok', 0.739, 3.07, (64, 2))" in (ROOT / page).read_text()

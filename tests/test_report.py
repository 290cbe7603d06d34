"""docs/physics.md is drawn from the benchmarks' JSON figures, and says which benchmark has not run."""

import json

from surrogate.report import main, physics_page


def test_the_page_carries_the_benchmark_figures_and_names_the_missing_ones(tmp_path):
    fe = {
        "n": 8,
        "seed": 0,
        "median_ratio": 0.93,
        "cantilever_median_ms": 2.5,
        "models": {
            "refined": {
                "median_ms": 27.25,
                "mean_ms": 60.0,
                "evaluations_median": 41,
                "ok": 0.75,
                "overshot": 0.25,
                "failed": 0.0,
            }
        },
    }
    (tmp_path / "fe.json").write_text(json.dumps(fe))
    page = physics_page(tmp_path)
    assert "| refined | 27.2 | 60.0 | 41 | 75.00% | 25.00% | 0.00% |" in page
    assert "refined / classic: 0.93" in page
    assert "Not run yet: `python benchmarks/continuum.py`" in page
    out = tmp_path / "docs" / "physics.md"
    assert main(["--reports", str(tmp_path), "--out", str(out)]) == 0
    assert out.read_text() == page

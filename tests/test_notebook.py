"""The walkthrough notebook runs as a user runs it (nbconvert from the repository root, the kernel
starting in notebooks/), on the small model and dataset, and shows its figures."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # executes the notebook on a trained model

ROOT = Path(__file__).resolve().parents[1]


def test_design_walkthrough_executes_with_its_figures(trained, small_dataset, tmp_path):
    _, _, run = trained
    env = os.environ | {"SURROGATE_MODEL": str(run / "models"), "SURROGATE_DATA": str(small_dataset)}
    jupyter = Path(sys.executable).with_name("jupyter")
    cmd = [str(jupyter), "nbconvert", "--execute", "--to", "html", "notebooks/design_walkthrough.ipynb"]
    proc = subprocess.run(
        [*cmd, "--output-dir", str(tmp_path)], cwd=ROOT, env=env, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    page = (tmp_path / "design_walkthrough.html").read_text()
    assert page.count('<div class="jp-RenderedImage') == 3  # the dataset, the quality maps, the front: inline
    for name in ("chips_can", "toothpaste_box", "juice_bottle"):
        assert f"{name} " in page
    assert str(run / "models") in page  # the answer says which model answered

"""The walkthrough notebook runs top to bottom (on the small model and dataset)."""

import os
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

pytestmark = pytest.mark.slow  # executes the notebook on a trained model

ROOT = Path(__file__).resolve().parents[1]


def test_design_walkthrough_executes(trained, small_dataset, monkeypatch):
    _, _, tmp = trained
    monkeypatch.setenv("SURROGATE_MODEL", str(tmp / "models"))
    monkeypatch.setenv("SURROGATE_DATA", str(small_dataset))
    nb = nbformat.read(ROOT / "notebooks" / "design_walkthrough.ipynb", as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(ROOT)}}).execute()
    printed = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))
    assert "chips_can" in printed and "toothpaste_box" in printed and "juice_bottle" in printed
    assert os.environ["SURROGATE_MODEL"].endswith("models")

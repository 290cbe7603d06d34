"""The `surrogate` command as a user runs it."""

import json
import subprocess
import sys

import pytest

from surrogate.cli import main


def test_solve_prints_json(capsys):
    assert (
        main(
            ["solve", "--a", "1.0", "--h", "13", "--force", "2", "--a1", "37.5", "--a2", "37.5", "--e2", "1", "--json"]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "ok"
    assert out["contact_force"] == pytest.approx(2.0, rel=5e-3)
    assert len(out["flank"]) == 64 and len(out["flank"][0]) == 2
    assert out["quality"] == pytest.approx(2 * abs(out["raw_winding"]))


def test_solve_classic_runs_the_centre_line_frame_which_is_softer(capsys):
    args = ["solve", "--a", "0.8", "--h", "10", "--force", "2", "--a1", "37.5", "--a2", "37.5", "--json"]
    assert main(args) == 0
    refined = json.loads(capsys.readouterr().out)
    assert main(args + ["--classic"]) == 0
    classic = json.loads(capsys.readouterr().out)
    assert classic["status"] == refined["status"] == "ok"
    assert classic["base_displacement"] > 1.05 * refined["base_displacement"]


def test_solve_plot_writes_a_png(tmp_path, capsys):
    out = tmp_path / "grasp.png"
    assert (
        main(["solve", "--a", "0.8", "--h", "10", "--force", "1", "--a1", "30", "--a2", "30", "--plot", str(out)]) == 0
    )
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "quality" in capsys.readouterr().out


def test_bad_input_exits_with_a_message():
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "surrogate.cli",
            "solve",
            "--a",
            "2",
            "--h",
            "1",
            "--force",
            "3",
            "--a1",
            "30",
            "--a2",
            "30",
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "rib thickness must be in (0, h)" in proc.stderr

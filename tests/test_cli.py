"""The `surrogate` command as a user runs it."""

import json
import subprocess
import sys
from pathlib import Path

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


def test_a_closed_pipe_ends_quietly():
    # `surrogate solve ... --json | head -c 100`: the reader is gone before the result is written.
    cmd = [sys.executable, "-m", "surrogate.cli", "solve", "--a", "0.8", "--h", "10", "--force", "3"]
    proc = subprocess.Popen(
        [*cmd, "--a1", "37.5", "--a2", "37.5", "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    proc.stdout.close()
    with proc.stderr:
        err = proc.stderr.read().decode()
    assert proc.wait() == 1 and "Traceback" not in err and "BrokenPipe" not in err


def test_version_and_help_with_a_line_per_option_and_an_example_per_command(capsys):
    from surrogate import __version__
    from surrogate.cli import build_parser

    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == f"surrogate {__version__}"
    parser = build_parser()
    commands = parser._subparsers._group_actions[0].choices
    assert set(commands) == {"solve", "design", "export", "fit"}
    for name, sub in commands.items():
        text = sub.format_help()
        assert f"example:\n  surrogate {name} " in text
        undocumented = [a.dest for a in sub._actions if a.dest != "help" and not a.help]
        assert not undocumented, f"{name}: {undocumented} have no help line"


def test_project_paths_resolve_from_any_working_directory(tmp_path, monkeypatch):
    from surrogate.paths import project_path, project_root

    monkeypatch.chdir(tmp_path)  # a notebook's kernel starts in notebooks/, a shell anywhere
    assert project_path("dvc.yaml") == project_root() / "dvc.yaml"
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "dvc.yaml").write_text("")
    assert project_path("models/dvc.yaml") == Path("models/dvc.yaml")  # the working directory's own first
    assert str(project_path("no/such/model")) == "no/such/model"  # an error names what was given
